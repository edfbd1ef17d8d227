//! The devices of a session, brought up through their lifecycles, and the one cleanup
//! path every exit takes: projector blank, pan/tilt halted (and parked, unless halting),
//! torque as configured, cameras stopped, then every device deactivated and finalized.

use std::sync::Arc;
use vilcap_api::{
    move_duration_secs, Active, Camera, Clock, DeviceError, DeviceInfo, MotionStatus, MoveCommand, PanTilt, Projector,
    Unconfigured,
};
use vilcap_scene::rig::TorqueAfterRun;

/// The devices as drivers hand them over, not yet configured.
pub struct DeviceSet {
    pub pan_tilt: Box<dyn PanTilt>,
    pub projector: Box<dyn Projector>,
    pub cameras: Vec<Box<dyn Camera>>,
}

pub struct ActiveRig {
    pub pan_tilt: Active<Box<dyn PanTilt>>,
    pub projector: Active<Box<dyn Projector>>,
    pub cameras: Vec<Active<Box<dyn Camera>>>,
}

fn up<D: vilcap_api::Lifecycle>(device: D) -> Result<Active<D>, DeviceError> {
    let inactive = Unconfigured::new(device).configure().map_err(|f| f.error)?;
    match inactive.activate() {
        Ok(active) => Ok(active),
        Err(failed) => {
            let error = failed.error;
            if let Err(f) = failed.device.finalize() {
                tracing::error!("finalizing after a failed activation: {}", f.error);
            }
            Err(error)
        }
    }
}

/// Configure and activate every device; on a failure, what was already active is
/// cleaned up again and the first error returned.
pub fn bring_up(set: DeviceSet, clock: &Arc<dyn Clock>) -> Result<ActiveRig, DeviceError> {
    let projector = up(set.projector)?;
    let mut rig = ActiveRig { pan_tilt: match up(set.pan_tilt) {
        Ok(p) => p,
        Err(e) => {
            let _ = projector.deactivate().map(|i| i.finalize());
            return Err(e);
        }
    }, projector, cameras: Vec::new() };
    for camera in set.cameras {
        match up(camera).and_then(|mut c| c.start_stream().map(|()| c)) {
            Ok(c) => rig.cameras.push(c),
            Err(e) => {
                let _ = cleanup(rig, &CleanupOptions { park: None, torque_after: TorqueAfterRun::Hold }, clock);
                return Err(e);
            }
        }
    }
    Ok(rig)
}

pub struct CleanupOptions {
    /// A cleanup move (none when halting or pausing).
    pub park: Option<MoveCommand>,
    pub torque_after: TorqueAfterRun,
}

#[derive(Debug, thiserror::Error)]
#[error("cleanup failed: {}", errors.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; "))]
pub struct CleanupFailed {
    pub errors: Vec<DeviceError>,
}

/// Wait for a move to finish on the clock: first the planned duration, then polls.
/// `bound_secs` is a safety bound in clock time.
pub fn wait_for_motion(pan_tilt: &dyn PanTilt, clock: &Arc<dyn Clock>, planned_secs: f64, bound_secs: f64) -> Result<(), DeviceError> {
    let start = clock.now();
    clock.sleep_secs(planned_secs);
    loop {
        match pan_tilt.motion_status()? {
            MotionStatus::Idle => return Ok(()),
            MotionStatus::Halted => {
                return Err(DeviceError::DeviceReported { device: pan_tilt.info().name, code: 0, message: "halted before the goal".into() })
            }
            MotionStatus::Fault { message } => {
                return Err(DeviceError::DeviceReported { device: pan_tilt.info().name, code: 1, message })
            }
            MotionStatus::Moving { .. } => {}
        }
        if clock.now().secs_since(start) > bound_secs {
            return Err(DeviceError::Timeout { device: pan_tilt.info().name, operation: "motion to finish".into(), after_secs: bound_secs });
        }
        clock.sleep_secs(0.01);
    }
}

/// The one cleanup path. Every step is tried even when an earlier one fails; any
/// failure makes the run `broken`.
pub fn cleanup(rig: ActiveRig, opts: &CleanupOptions, clock: &Arc<dyn Clock>) -> Result<Vec<DeviceInfo>, CleanupFailed> {
    let mut errors = Vec::new();
    let ActiveRig { mut pan_tilt, mut projector, cameras } = rig;
    let mut note = |r: Result<(), DeviceError>| {
        if let Err(e) = r {
            tracing::error!("cleanup: {e}");
            errors.push(e);
        }
    };
    note(projector.blank().map(|_| ()));
    note(pan_tilt.halt());
    if let Some(park) = &opts.park {
        let from = pan_tilt.position();
        note(from.and_then(|from| {
            pan_tilt.start_move(park)?;
            let planned = move_duration_secs(from, park);
            wait_for_motion(&**pan_tilt, clock, planned, planned * 2.0 + 5.0)
        }));
    }
    note(pan_tilt.set_torque(matches!(opts.torque_after, TorqueAfterRun::Hold)));
    let mut infos = Vec::new();
    for mut camera in cameras {
        note(camera.stop_stream());
        note(camera.deactivate().map_err(|f| f.error).and_then(|i| i.finalize().map_err(|f| f.error)).map(|info| infos.push(info)));
    }
    note(projector.deactivate().map_err(|f| f.error).and_then(|i| i.finalize().map_err(|f| f.error)).map(|info| infos.push(info)));
    note(pan_tilt.deactivate().map_err(|f| f.error).and_then(|i| i.finalize().map_err(|f| f.error)).map(|info| infos.push(info)));
    if errors.is_empty() {
        Ok(infos)
    } else {
        Err(CleanupFailed { errors })
    }
}
