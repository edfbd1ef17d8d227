//! Probe patterns' frames: the probe composed for a pose at one level, through the
//! compositing shader (`vilcap-projector`'s GpuComposer), or through its CPU reference
//! where this machine has no GPU adapter at all (the same maths; the run says which).

use std::sync::Arc;

use nalgebra::{Isometry3, Point3};
use vilcap_illumination::compose::{compose_frame, ComposeSetup, FramePose, ProbeMips, ScreenPixels};
use vilcap_projector::compose::GpuComposer;
use vilcap_projector::{AdapterChoice, HeadlessConfig};
use vilcap_scene::probe::EnvRotation;

use crate::engine::PatternComposer;
use crate::plan::View;

/// Where the board is for a view (the rig's kinematics, calibrated or true).
pub type BoardPose = Box<dyn Fn(View) -> Isometry3<f64> + Send>;

pub struct ProbeFrames {
    screen: ScreenPixels,
    setup: ComposeSetup,
    mips: ProbeMips,
    env: EnvRotation,
    object_point_board_m: Point3<f64>,
    board_pose: BoardPose,
    gpu: Option<GpuComposer>,
    /// Why the CPU reference composes (no GPU adapter), for the run's log.
    pub cpu_reason: Option<String>,
}

impl ProbeFrames {
    pub fn new(screen: ScreenPixels, setup: ComposeSetup, mips: ProbeMips, env: EnvRotation, object_point_board_m: Point3<f64>, board_pose: BoardPose) -> ProbeFrames {
        let config = HeadlessConfig::new("compose", screen.width, screen.height).with_adapter(AdapterChoice::Default);
        let (gpu, cpu_reason) = match GpuComposer::open(&config, &screen, &setup).and_then(|mut g| g.set_probe(&mips).map(|_| g)) {
            Ok(g) => (Some(g), None),
            Err(e) => (None, Some(e.to_string())),
        };
        ProbeFrames { screen, setup, mips, env, object_point_board_m, board_pose, gpu, cpu_reason }
    }

    pub fn on_gpu(&self) -> bool {
        self.gpu.is_some()
    }
}

impl PatternComposer for ProbeFrames {
    fn compose(&mut self, level: i32, view: View, width: u32, height: u32) -> Result<Arc<[f32]>, String> {
        if (width, height) != (self.screen.width, self.screen.height) {
            return Err(format!("the projector is {width} × {height}; the screen calibration is {} × {}", self.screen.width, self.screen.height));
        }
        if self.setup.range.index_of(level).is_none() {
            return Err(format!("probe level {level} is outside the levels {} ..= {}", self.setup.range.min, self.setup.range.max));
        }
        let world_from_board = (self.board_pose)(view);
        let pose = FramePose::new(&world_from_board, self.object_point_board_m, &self.env.probe_from_board());
        let levels = vec![Some(level); self.setup.regions.len()];
        let rgb = match &mut self.gpu {
            Some(gpu) => gpu.compose_rgb(&pose, &levels).map_err(|e| e.to_string())?,
            None => compose_frame(&self.screen, &self.setup, &pose, &self.mips, None, &levels).map_err(|e| e.to_string())?.rgb,
        };
        Ok(rgb.iter().map(|k| f32::from(*k) / 255.0).collect())
    }
}

/// The probe of a plan as a lat-long probe: the built-in sky or the file, scaled.
pub fn plan_probe_mips(probe: &crate::plan::PlanProbe) -> Result<ProbeMips, String> {
    use vilcap_scene::probe::{default_sky_probe, load_probe, PrefilteredProbe};
    let mut latlong = if probe.source == crate::plan::probe::SKY_SOURCE {
        default_sky_probe(probe.latlong_width_px).map_err(|e| format!("the built-in sky: {e}"))?
    } else {
        let (latlong, report) = load_probe(std::path::Path::new(&probe.source), None, Some(probe.latlong_width_px)).map_err(|e| e.to_string())?;
        if !report.is_clean() {
            tracing::warn!("probe {}: {} texels were negative, NaN or infinite and are shown as 0", probe.source, report.bad_count());
        }
        latlong
    };
    for texel in latlong.rgb_mut() {
        for c in texel.iter_mut() {
            *c *= probe.scale as f32;
        }
    }
    Ok(ProbeMips::from_prefiltered(&PrefilteredProbe::new(&latlong)))
}

/// A twin dry run's compositor: the twin's true calibration at the engine's projector
/// resolution (one region: every pixel at the same scale), the world's kinematics.
pub fn twin_probe_frames(rig: &vilcap_scene::RigFile, world: &vilcap_scene::world::World, probe: &crate::plan::PlanProbe) -> Result<ProbeFrames, String> {
    use vilcap_illumination::compose::{white_region_scales, RegionGrid};
    use vilcap_illumination::levels::LevelRange;
    use vilcap_twin::rig::{PreparedRig, TruthOptions};
    // The calibration needs the screen and the projector only: light paths the twin
    // cannot render (a plain-simulator run may have them) do not change it.
    let mut calibration_world = world.clone();
    let paths = &mut calibration_world.spec.light_paths;
    (paths.object_interreflection, paths.board_bounce, paths.room_bounce, paths.corner_interreflection) = (false, false, false, false);
    paths.path_depth = paths.path_depth.min(1);
    let rig_world = crate::twin_world::rig_world(rig, &calibration_world, 1).map_err(|e| e.to_string())?;
    let object_point_board_m = Point3::from(rig_world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m));
    let prepared = PreparedRig::new(rig_world).map_err(|e| e.to_string())?;
    let truth = prepared
        .true_calibration(&TruthOptions { rig_name: rig.name.clone(), counts_per_sec_per_radiance_rel: 1.0, ..Default::default() })
        .map_err(|e| e.to_string())?;
    let screen = truth.screen.as_ref().ok_or("the twin's truth has no screen")?;
    let response = truth.projector_response.as_ref().ok_or("the twin's truth has no projector response")?;
    let mixing = truth.cameras.first().and_then(|c| c.mixing.as_ref()).ok_or("the twin's truth has no mixing (no camera)")?;
    let pixels = ScreenPixels::from_calibration(screen, truth.screen_flat_field.as_ref(), RegionGrid { columns: 1, rows: 1 }).map_err(|e| e.to_string())?;
    let scales = white_region_scales(&pixels, mixing, response, None).map_err(|e| e.to_string())?;
    let range = LevelRange::new(probe.level_min, probe.level_max).map_err(|e| e.to_string())?;
    let setup = ComposeSetup::new(mixing, response, None, &scales, range).map_err(|e| e.to_string())?;
    let [yaw, pitch, roll] = probe.rotation_deg;
    let env = EnvRotation::from_yaw_pitch_roll_deg(yaw, pitch, roll).map_err(|e| e.to_string())?;
    let mips = plan_probe_mips(probe)?;
    let world = world.clone();
    let board_pose: BoardPose = Box::new(move |v: View| world.world_from_board(v.pan_rad, v.tilt_rad));
    Ok(ProbeFrames::new(pixels, setup, mips, env, object_point_board_m, board_pose))
}
