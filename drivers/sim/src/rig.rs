//! Build the plain simulated devices a rig file names, coupled into one world.

use crate::camera::SimCamera;
use crate::pan_tilt::{SimPanTilt, SimPanTiltHandle};
use crate::projector::{SimProjector, SimProjectorHandle};
use crate::world::SimWorld;
use std::sync::Arc;
use vilcap_api::{SimCameraHandle, AxisLimits, Camera, Clock, PanTilt, PanTiltLimits, PanTiltPosition, Projector};
use vilcap_scene::rig::{RigFile, SimulationSpec};

pub struct SimDevices {
    pub pan_tilt: Box<dyn PanTilt>,
    pub projector: Box<dyn Projector>,
    pub cameras: Vec<Box<dyn Camera>>,
    pub handles: SimHandles,
}

/// Read-only views and fault switches of every simulated device, for tests.
#[derive(Clone)]
pub struct SimHandles {
    pub pan_tilt: SimPanTiltHandle,
    pub projector: SimProjectorHandle,
    pub cameras: Vec<SimCameraHandle>,
    /// Late frames, where the simulator has a screen to be late on (the twin's).
    pub projector_faults: Option<std::sync::Arc<dyn vilcap_api::SimProjectorControl>>,
}

/// The plain simulators' defaults where a rig file has no `[simulation]` table.
pub fn default_physics() -> SimulationSpec {
    SimulationSpec {
        electrons_per_count: 2.0,
        read_noise_electrons: 6.0,
        full_well_electrons: 8000.0,
        dark_current_electrons_per_sec: 20.0,
        white_signal_electrons_per_sec: 200_000.0,
    }
}

pub fn rig_limits(rig: &RigFile) -> PanTiltLimits {
    let p = &rig.pan_tilt;
    PanTiltLimits {
        pan: AxisLimits { min_rad: p.pan_min_deg.to_radians(), max_rad: p.pan_max_deg.to_radians() },
        tilt: AxisLimits { min_rad: p.tilt_min_deg.to_radians(), max_rad: p.tilt_max_deg.to_radians() },
        max_speed_rad_per_sec: p.max_speed_deg_per_sec.to_radians(),
        max_accel_rad_per_sec2: p.max_accel_deg_per_sec2.to_radians(),
    }
}

/// Every device of `rig` as a plain simulator (whatever driver the file names: a dry
/// run replaces every device). `initial` is where the pan/tilt was left.
pub fn build_sim_rig(rig: &RigFile, seed: u64, initial: PanTiltPosition, clock: Arc<dyn Clock>) -> SimDevices {
    let pan_tilt = SimPanTilt::new("pan_tilt", rig_limits(rig), initial, clock.clone());
    let pr = &rig.projector;
    let projector = SimProjector::new("projector", pr.width_px, pr.height_px, pr.refresh_hz, pr.latency_frames, clock.clone());
    // `RigFile::parse` checked `[sync]`, so its layout and views exist.
    let frame_code = rig.sync.as_ref().and_then(|s| s.layout((pr.width_px, pr.height_px)).ok());
    let world = SimWorld { pan_tilt: pan_tilt.handle(), projector: projector.handle(), seed, frame_code };
    let physics = rig.simulation.clone().unwrap_or_else(default_physics);
    let cameras: Vec<SimCamera> = rig
        .cameras
        .iter()
        .map(|c| {
            let view = rig.sync.as_ref().and_then(|s| s.view(&c.name, (c.width_px, c.height_px))).and_then(Result::ok);
            SimCamera::new(c, &physics, world.clone(), clock.clone()).with_code_view(view)
        })
        .collect();
    let handles = SimHandles {
        pan_tilt: pan_tilt.handle(),
        projector: projector.handle(),
        cameras: cameras.iter().map(SimCamera::handle).collect(),
        projector_faults: None,
    };
    SimDevices {
        pan_tilt: Box::new(pan_tilt),
        projector: Box::new(projector),
        cameras: cameras.into_iter().map(|c| Box::new(c) as Box<dyn Camera>).collect(),
        handles,
    }
}
