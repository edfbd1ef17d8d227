//! `vilcap bench <area>`: every figure an issue names, measured when the command runs.

pub mod calibration;
pub mod calibration_chain;
pub mod calibration_chart;
pub mod calibration_colour;
pub mod calibration_flat;
pub mod calibration_kinematics;
pub mod calibration_registration;
pub mod calibration_screen;
pub mod calibration_sphere;
pub mod calibration_views;
pub mod drivers;
pub mod drivers_board;
pub mod drivers_code;
pub mod engine;
pub mod figure;
pub mod illumination;
pub mod illumination_coverage;
pub mod illumination_multiplex;
pub mod illumination_pose;
pub mod illumination_rig;
pub mod slf;
pub mod slf_data;
pub mod slf_heldout;
pub mod slf_speed;
pub mod twin;

pub use figure::{Bound, Figure, Kind};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Area {
    Engine,
    Twin,
    Slf,
    Illumination,
    Drivers,
    Calibration,
}

impl Area {
    pub const ALL: [Area; 6] = [Area::Engine, Area::Twin, Area::Slf, Area::Illumination, Area::Drivers, Area::Calibration];
    pub fn name(self) -> &'static str {
        match self {
            Area::Engine => "engine",
            Area::Twin => "twin",
            Area::Slf => "slf",
            Area::Illumination => "illumination",
            Area::Drivers => "drivers",
            Area::Calibration => "calibration",
        }
    }
}

/// Measure an area's figures in a scratch folder of its own (never the source tree).
pub fn run_area(area: Area, accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let scratch = tempfile::Builder::new().prefix(&format!("vilcap-bench-{}-", area.name())).tempdir().map_err(|e| e.to_string())?;
    match area {
        Area::Engine => engine::figures(accuracy, timing, scratch.path()),
        Area::Twin => twin::figures(accuracy, timing),
        Area::Slf => slf::figures(accuracy, timing),
        Area::Illumination => illumination::figures(accuracy, timing),
        Area::Drivers => drivers::figures(accuracy, timing),
        Area::Calibration => calibration::figures(accuracy, timing),
    }
}
