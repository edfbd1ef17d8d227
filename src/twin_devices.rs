//! A dry run on the digital twin: the plain simulated pan/tilt for motion and timing,
//! the plain projector wrapped so that its frames reach the twin's screen, and twin
//! cameras that render the rig at each exposure through the sensor model.
//!
//! The camera reads the pan/tilt's true axis angles and turns them into the board's
//! pose with the world's TRUE kinematics (axis offsets, non-orthogonality), not the
//! calibrated ones: a capture that trusts a wrong calibration is then visibly wrong.

use std::sync::Arc;
use vilcap_api::{Camera, Clock, ClockTime, PanTiltPosition, SimCameraHandle};
use vilcap_scene::calibration::PanTiltKinematics;
use vilcap_scene::rig::RigFile;
use vilcap_sim::{build_sim_rig, default_physics, SimDevices, SimHandles};
use vilcap_twin::devices::{BoardPoseSource, SceneRenderer, ScreenTimeline, TwinCamera, TwinCameraConfig, TwinCameraHandle, TwinProjector, TwinProjectorHandle};

/// The twin's own fault switches, beyond those every simulated camera has.
#[derive(Clone)]
pub struct TwinHandles {
    pub projector: TwinProjectorHandle,
    pub cameras: Vec<TwinCameraHandle>,
}

/// What the twin's cameras look at: a renderer of the world, its true kinematics, and
/// each camera's vignetting (`1 − V` at the farthest corner; by camera index, missing = 0).
pub struct TwinWorld {
    pub renderer: Arc<dyn SceneRenderer>,
    pub kinematics: PanTiltKinematics,
    pub vignetting_corner_fraction: Vec<f64>,
    /// The projector lamp's warm-up and drift over the run.
    pub lamp: vilcap_twin::devices::LampModel,
}

struct PanTiltPose {
    handle: vilcap_sim::SimPanTiltHandle,
    kinematics: PanTiltKinematics,
}

impl BoardPoseSource for PanTiltPose {
    /// The plain simulator answers for the clock's present, which is the exposure's
    /// start; the engine exposes only after the settle, when the axes are still.
    fn world_from_board_at(&self, _t: ClockTime) -> nalgebra::Isometry3<f64> {
        let p = self.handle.position_now();
        self.kinematics.world_from_board(p.pan_rad, p.tilt_rad)
    }
}

/// Every device of `rig` on the twin. `threads` is the sensor's worker count.
pub fn build_twin_rig(
    rig: &RigFile,
    seed: u64,
    initial: PanTiltPosition,
    clock: Arc<dyn Clock>,
    world: &TwinWorld,
    threads: usize,
) -> Result<(SimDevices, TwinHandles), String> {
    let plain = build_sim_rig(rig, seed, initial, clock.clone());
    let screen = ScreenTimeline::new();
    let projector = TwinProjector::new(plain.projector, screen.clone());
    let projector_handle = projector.handle();
    let pose: Arc<dyn BoardPoseSource> = Arc::new(PanTiltPose { handle: plain.handles.pan_tilt.clone(), kinematics: world.kinematics.clone() });
    let physics = rig.simulation.clone().unwrap_or_else(default_physics);
    let mut cameras: Vec<Box<dyn Camera>> = Vec::new();
    let mut camera_handles = Vec::new();
    let mut twin_handles = Vec::new();
    for (index, spec) in rig.cameras.iter().enumerate() {
        let mut config = TwinCameraConfig::from_rig(spec, &physics, index, seed)?;
        config.threads = threads.max(1);
        config.vignetting_at_corner = world.vignetting_corner_fraction.get(index).copied().unwrap_or(0.0);
        config.lamp = world.lamp;
        let camera = TwinCamera::new(config, pose.clone(), screen.clone(), world.renderer.clone(), clock.clone());
        camera_handles.push(SimCameraHandle(Arc::new(camera.handle())));
        twin_handles.push(camera.handle());
        cameras.push(Box::new(camera));
    }
    let handles = SimHandles {
        pan_tilt: plain.handles.pan_tilt,
        projector: plain.handles.projector,
        cameras: camera_handles,
        projector_faults: Some(Arc::new(projector_handle.clone())),
    };
    Ok((
        SimDevices { pan_tilt: plain.pan_tilt, projector: Box::new(projector), cameras, handles },
        TwinHandles { projector: projector_handle, cameras: twin_handles },
    ))
}
