//! One calibration step of the wizard: its name, what the person is told to do, what
//! it measures, the checks it is judged by on the spot, and the tables it fills.
//!
//! A step runs against a [`StepContext`] (the rig, the camera, the attempt number that
//! reseeds the twin's noise on a redo, the step's parameters from the steps file, and the
//! calibration built so far) and returns a [`StepOutcome`]. Nothing is written to the
//! set until the person (or the steps file) accepts the outcome.

use crate::bench::figure::Figure;
use std::collections::BTreeMap;
use vilcap_scene::calibration::{CalibrationSet, CameraCalibration};
use vilcap_scene::LoadedRig;

/// The steps in the order the wizard takes them (seed §5.2: the camera first, then the
/// screen's geometry and the sphere, the screen's flat field from the sphere, the
/// projector's colour (which divides by that flat field), the camera's colour against
/// the probe's (a chart), the unit, then the object).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum StepId {
    Intrinsics,
    PhotonTransfer,
    CameraResponse,
    Dark,
    CameraFlatField,
    PlanarScreen,
    Sphere,
    ScreenFlatField,
    ProjectorColour,
    ColourTransform,
    Kinematics,
    Registration,
}

pub const ALL_STEPS: [StepId; 12] = [
    StepId::Intrinsics,
    StepId::PhotonTransfer,
    StepId::CameraResponse,
    StepId::Dark,
    StepId::CameraFlatField,
    StepId::PlanarScreen,
    StepId::Sphere,
    StepId::ScreenFlatField,
    StepId::ProjectorColour,
    StepId::ColourTransform,
    StepId::Kinematics,
    StepId::Registration,
];

impl StepId {
    /// The name in steps files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            StepId::Intrinsics => "intrinsics",
            StepId::CameraResponse => "camera-response",
            StepId::PhotonTransfer => "photon-transfer",
            StepId::Dark => "dark",
            StepId::CameraFlatField => "camera-flat-field",
            StepId::ProjectorColour => "projector-colour",
            StepId::ColourTransform => "colour-transform",
            StepId::PlanarScreen => "planar-screen",
            StepId::Sphere => "sphere",
            StepId::ScreenFlatField => "screen-flat-field",
            StepId::Kinematics => "kinematics",
            StepId::Registration => "registration",
        }
    }

    pub fn parse(name: &str) -> Option<StepId> {
        ALL_STEPS.into_iter().find(|s| s.name() == name)
    }

    /// The parameters a steps file may give the step (`[params.<step>]`), each a
    /// whole number with its default and least value; any other key is refused when
    /// the file is read.
    pub fn params(self) -> &'static [ParamSpec] {
        use crate::bench::calibration_colour::{BLACK_FRAMES, FRAMES_PER_PATCH};
        use crate::bench::calibration_registration::BOARD_POINTS;
        use super::steps_rig::KINEMATICS_DEFAULT_POSES;
        use vilcap_calibrate::{MIN_KINEMATICS_POSES, MIN_LINEAR_LEVELS, MIN_LIT_FRAMES, MIN_VIEWS};
        // A struct literal of constants, so each slice is a promoted constant.
        macro_rules! p {
            ($key:literal, $default:expr, $min:expr) => {
                ParamSpec { key: $key, default: $default, min: $min }
            };
        }
        match self {
            StepId::Intrinsics => &[p!("views", 30, MIN_VIEWS)],
            StepId::PhotonTransfer => &[p!("levels", 11, MIN_LINEAR_LEVELS + 1)],
            StepId::CameraResponse => &[p!("frames_per_exposure", 2, 1)],
            StepId::Dark => &[p!("frames_per_exposure", 1, 1)],
            StepId::CameraFlatField => &[p!("lit_frames", 16, MIN_LIT_FRAMES), p!("capped_frames", 8, 1)],
            StepId::PlanarScreen => &[],
            StepId::Sphere => &[],
            StepId::ScreenFlatField => &[],
            StepId::ProjectorColour => &[p!("frames_per_patch", FRAMES_PER_PATCH, 1), p!("black_frames", BLACK_FRAMES, 1), p!("ramp_stride", 1, 1)],
            StepId::ColourTransform => &[p!("lit_frames", 4, 1), p!("capped_frames", 4, 1)],
            StepId::Kinematics => &[p!("poses", KINEMATICS_DEFAULT_POSES, MIN_KINEMATICS_POSES)],
            StepId::Registration => &[p!("board_points", BOARD_POINTS, 0), p!("marked_points", 0, 0)],
        }
    }

    /// The one rule for a parameter's value, applied where a steps file is read (with
    /// its line) and where a step reads it: `None` is the default; otherwise a whole
    /// number of at least the least value. An undeclared key is an error too.
    pub fn param_value(self, key: &str, value: Option<&toml::Value>) -> Result<usize, String> {
        let Some(spec) = self.params().iter().find(|p| p.key == key) else {
            let keys = self.params();
            let takes = if keys.is_empty() { "the step takes no parameters".to_string() } else { format!("it takes {}", keys.iter().map(|k| format!("`{}`", k.key)).collect::<Vec<_>>().join(", ")) };
            return Err(format!("`{key}` is not a parameter of `{}` ({takes})", self.name()));
        };
        match value {
            None => Ok(spec.default),
            Some(toml::Value::Integer(v)) if *v >= spec.min as i64 => Ok(*v as usize),
            Some(other) => Err(format!("`{key}` must be a whole number of at least {}, not {other}", spec.min)),
        }
    }

    /// What the person places where before the step runs.
    pub fn instructions(self) -> &'static str {
        match self {
            StepId::Intrinsics => "Hold the printed 6 x 5 AprilTag board (tag36h11, 40 mm tags; `targets/board-6x5.svg`, written by the wizard) before the camera at 0.3-0.7 m. Move it through every part of the image, tilted up to 45 degrees, one view per capture.",
            StepId::CameraResponse => "Put the grey card before the lens, evenly lit by a steady lamp; the wizard sweeps the exposure from 1 ms until the card clips.",
            StepId::PhotonTransfer => "Put the diffuser on the lens and light it evenly with the projector; the wizard steps the light from dark to past saturation.",
            StepId::Dark => "Cap the lens. The wizard takes dark frames from 1 ms to 2 s.",
            StepId::CameraFlatField => "Put the white flat-field target before the lens, evenly lit, then cap the lens when asked.",
            StepId::ProjectorColour => "Aim the camera at the screen's centre. The projector shows uniform patches of every primary and mixture; keep the room dark.",
            StepId::PlanarScreen => "Lay the tracking board on the pan/tilt unit and tape a printed tag sheet (`targets/sheet.svg`) on each screen plane; the projector shows its own tags.",
            StepId::Sphere => "Put the mirrored sphere on the board at the object's place; the projector shows blocks of a 9 x 9 grid, coded over frames.",
            StepId::ScreenFlatField => "Leave the mirrored sphere where it is; the projector shows blocks of white one group at a time, and the camera reads each block's reflection.",
            StepId::ColourTransform => "Hold the colour chart on its tag mount (`targets/chart-mount.svg`, the 24-patch ColorChecker fixed in the band between tags 200-203, its dark-skin patch at the top left) square to the camera at about 0.5 m, filling the image's centre, lit evenly by the reference lamp; the wizard shoots it through the red, green and blue filters, then with the lens capped.",
            StepId::Kinematics => "Put the tracking board on the pan/tilt unit; the wizard moves the unit through its range and tracks the board at each pose.",
            StepId::Registration => "Put the object on the board and scan it with the board in view (or mark at least four points on both).",
        }
    }
}

/// Everything a step needs to run.
pub struct StepContext<'a> {
    pub rig: &'a LoadedRig,
    /// The camera the step calibrates (the rig's first by default).
    pub camera: &'a str,
    /// 0 for the first try; a redo counts up, so the twin draws new noise.
    pub attempt: u32,
    /// The run's seed (the steps file's `seed`), mixed with the step and the attempt.
    pub seed: u64,
    /// The step's table from the steps file (`[steps.intrinsics]` …); empty by default.
    pub params: &'a toml::Table,
    /// The calibration accepted so far (a step may build on an earlier one).
    pub so_far: &'a CalibrationSet,
    pub threads: usize,
}

/// A step parameter: its key, default and least value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamSpec {
    pub key: &'static str,
    pub default: usize,
    pub min: usize,
}

impl StepContext<'_> {
    /// A seed for this step and attempt.
    pub fn step_seed(&self, step: StepId) -> u64 {
        vilcap_twin::hash::splitmix64(self.seed ^ ((step as u64) << 32) ^ u64::from(self.attempt))
    }

    /// Parameter `key` of `step`: its value (checked by `StepId::param_value`, the rule
    /// the steps file was read with) or its default.
    pub fn param(&self, step: StepId, key: &str) -> Result<usize, String> {
        step.param_value(key, self.params.get(key))
    }
}

/// A grey picture of what the camera saw, for the wizard's preview (values 0–1).
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    pub width_px: u32,
    pub height_px: u32,
    pub grey: Vec<f32>,
    pub caption: String,
}

impl Preview {
    /// An 8-bit grey image (the detector's view) as 0–1.
    pub fn from_gray(gray: &vilcap_apriltag::GrayImage, caption: String) -> Preview {
        Preview { width_px: gray.width, height_px: gray.height, grey: gray.pixels.iter().map(|p| f32::from(*p) / 255.0).collect(), caption }
    }

    /// Linear values scaled so the brightest is 1.
    pub fn scaled_to_peak(width_px: u32, height_px: u32, values: &[f32], caption: String) -> Preview {
        let peak = values.iter().copied().fold(0.0f32, f32::max).max(f32::MIN_POSITIVE);
        Preview { width_px, height_px, grey: values.iter().map(|v| (v / peak).clamp(0.0, 1.0)).collect(), caption }
    }

    /// Raw counts as grey: 0 at `pedestal_counts`, 1 at `top_counts`.
    pub fn from_counts(width_px: u32, height_px: u32, samples: &[u16], pedestal_counts: f64, top_counts: f64, caption: String) -> Preview {
        let grey = samples.iter().map(|z| ((f64::from(*z) - pedestal_counts) / (top_counts - pedestal_counts)).clamp(0.0, 1.0) as f32).collect();
        Preview { width_px, height_px, grey, caption }
    }
}

/// The tables a step's result fills, applied to the set when it is accepted.
pub type Apply = Box<dyn Fn(&mut CalibrationSet) + Send + Sync>;

/// What a step measured and fitted, not yet in the calibration.
pub struct StepOutcome {
    /// Judged on the spot: residuals, coverage, outliers (`Bound::AtMost`/`AtLeast`),
    /// beside reported ones. Any failing check offers a redo.
    pub checks: Vec<Figure>,
    /// What goes into the provenance's residuals (names end in a unit of
    /// `vilcap_scene::calibration::RESIDUAL_UNITS`).
    pub residuals: BTreeMap<String, f64>,
    /// What the step took in, for the provenance (e.g. `intrinsics: 30 board views`).
    pub inputs: Vec<String>,
    /// Outliers or warnings worth a line each (e.g. a view far off the others).
    pub notes: Vec<String>,
    pub preview: Option<Preview>,
    pub apply: Apply,
}

impl StepOutcome {
    pub fn passes(&self) -> bool {
        self.checks.iter().all(Figure::passes)
    }
}

/// The camera's entry in the set, added if it is not there yet.
pub fn camera_entry<'s>(set: &'s mut CalibrationSet, name: &str) -> &'s mut CameraCalibration {
    if let Some(i) = set.cameras.iter().position(|c| c.name == name) {
        return &mut set.cameras[i];
    }
    set.cameras.push(CameraCalibration::named(name));
    set.cameras.last_mut().expect("just pushed")
}

/// The boards the steps ask a person to print: the intrinsics board and the planar
/// screen's sheet (the bench's own boards, so the twin and the print agree).
pub fn printed_boards() -> Vec<(&'static str, vilcap_apriltag::Board)> {
    vec![
        ("board-6x5", crate::bench::calibration_views::board()),
        ("sheet", crate::bench::calibration_screen::sheet_board()),
        // The colour chart's mount: its four tags; the chart goes in the band between the rows.
        ("chart-mount", vilcap_calibrate::ColourChart::classic().board),
    ]
}

#[cfg(test)]
mod param_table_tests {
    use super::*;

    /// docs/calibration-wizard.md lists every step's parameters as `StepId::params` has them.
    #[test]
    fn the_documented_parameter_table_is_the_code_s() {
        let doc = include_str!("../../docs/calibration-wizard.md");
        for step in ALL_STEPS {
            let params = step.params();
            if params.is_empty() {
                continue;
            }
            let row = format!(
                "| `{}` | {} |",
                step.name(),
                params.iter().map(|p| format!("`{}` ({}, {})", p.key, p.default, p.min)).collect::<Vec<_>>().join(", ")
            );
            assert!(doc.contains(&row), "docs/calibration-wizard.md lacks the row {row}");
        }
    }
}
