//! The devices a rig file names, built from their drivers for a real capture: serial
//! pan/tilt units behind a wire log, the headless projector, GigE Vision and still
//! cameras (`real_cameras.rs`). The projector window and V4L2 cameras arrive with their
//! issue; until then a capture may pair real devices with the plain simulators for the
//! rest (which then see a still object).

use std::sync::Arc;
use vilcap_api::{Camera, Clock, DeviceError, Logged, PanTilt, PanTiltPosition, Projector, WireLog};
use vilcap_scene::rig::{CameraDriver, PanTiltDriver, ProjectorDriver, RigFile};
use vilcap_sim::{build_sim_rig, SimHandles};

pub struct RealDevices {
    pub pan_tilt: Box<dyn PanTilt>,
    pub projector: Box<dyn Projector>,
    pub cameras: Vec<Box<dyn Camera>>,
    /// Handles of the devices that are simulated, where any are.
    pub sim: Option<SimHandles>,
}

fn serial_port(rig: &RigFile) -> Result<String, DeviceError> {
    let port = rig.pan_tilt.port.clone().ok_or_else(|| DeviceError::Transport {
        device: "pan_tilt".into(),
        message: format!("rig {} names a serial pan/tilt without `port`", rig.name),
    })?;
    if !port.starts_with("/dev/serial/by-id/") && !port.starts_with("/dev/pts/") {
        // A stable name survives replugging and reboots; /dev/ttyUSB0 may become
        // another device.
        tracing::warn!("pan_tilt.port = {port}: prefer the stable name under /dev/serial/by-id/");
    }
    Ok(port)
}

/// The pan/tilt the rig names; `None` for the plain simulator (the caller has it).
pub fn pan_tilt(rig: &RigFile, clock: &Arc<dyn Clock>, wire: &WireLog) -> Result<Option<Box<dyn PanTilt>>, DeviceError> {
    let pt = &rig.pan_tilt;
    Ok(match pt.driver {
        PanTiltDriver::Sim => None,
        PanTiltDriver::FlirPtu => {
            let port = serial_port(rig)?;
            let link = vilcap_serial::open_serial("pan_tilt", &port, pt.baud.unwrap_or(9600))?;
            Some(Box::new(vilcap_ptu_flir::FlirPtu::new(
                "pan_tilt",
                Box::new(Logged { inner: link, log: wire.clone() }),
                clock.clone(),
                vilcap_ptu_flir::FlirConfig::default(),
            )))
        }
        PanTiltDriver::Dynamixel => {
            let port = serial_port(rig)?;
            let link = vilcap_serial::open_serial("pan_tilt", &port, pt.baud.unwrap_or(57600))?;
            let config = vilcap_dynamixel::DynamixelConfig::new("pan_tilt", pt.pan_id.unwrap_or(1), pt.tilt_id.unwrap_or(2));
            Some(Box::new(vilcap_dynamixel::DynamixelPanTilt::new(config, Box::new(Logged { inner: link, log: wire.clone() }))))
        }
    })
}

/// The projector the rig names; `None` for the plain simulator.
pub fn projector(rig: &RigFile, clock: &Arc<dyn Clock>) -> Result<Option<Box<dyn Projector>>, DeviceError> {
    let pr = &rig.projector;
    Ok(match pr.driver {
        ProjectorDriver::Sim => None,
        ProjectorDriver::Headless => Some(Box::new(vilcap_projector::HeadlessProjector::new(
            vilcap_projector::HeadlessConfig::new("projector", pr.width_px, pr.height_px).with_refresh_hz(pr.refresh_hz),
            clock.clone(),
        ))),
        ProjectorDriver::Window => {
            return Err(DeviceError::Unsupported {
                device: "projector".into(),
                what: "the fullscreen window output is not in this build yet (use `headless` or `sim`)".into(),
            })
        }
    })
}

pub fn build(rig: &RigFile, seed: u64, initial: PanTiltPosition, clock: Arc<dyn Clock>, wire: WireLog) -> Result<RealDevices, DeviceError> {
    let sims = build_sim_rig(rig, seed, initial, clock.clone());
    let pan_tilt = pan_tilt(rig, &clock, &wire)?.unwrap_or(sims.pan_tilt);
    let projector = projector(rig, &clock)?.unwrap_or(sims.projector);
    let mut cameras = Vec::new();
    for (spec, sim_camera) in rig.cameras.iter().zip(sims.cameras) {
        match spec.driver {
            CameraDriver::Sim => cameras.push(sim_camera),
            CameraDriver::Aravis => cameras.push(crate::real_cameras::aravis(spec, &clock)),
            CameraDriver::Still => cameras.push(crate::real_cameras::still_folder(spec, &clock)?),
            CameraDriver::V4l => {
                return Err(DeviceError::Unsupported {
                    device: spec.name.clone(),
                    what: "no V4L2 camera driver in this build yet (use `aravis`, `still` or `sim`)".into(),
                })
            }
        }
    }
    Ok(RealDevices { pan_tilt, projector, cameras, sim: Some(sims.handles) })
}
