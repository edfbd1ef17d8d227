//! The devices a rig file names, built from their drivers for a real capture: serial
//! pan/tilt units behind a wire log, the headless projector or the fullscreen window on a
//! chosen monitor, GigE Vision, V4L2 and still cameras (`real_cameras.rs`). A capture may
//! pair real devices with the plain simulators for the rest (which then see a still
//! object).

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
    // `RigFile::parse` checked the layout against the projector.
    let code = rig.sync.as_ref().and_then(|s| s.layout((pr.width_px, pr.height_px)).ok());
    Ok(match pr.driver {
        ProjectorDriver::Sim => None,
        ProjectorDriver::Headless => Some(Box::new(vilcap_projector::HeadlessProjector::new(
            vilcap_projector::HeadlessConfig::new("projector", pr.width_px, pr.height_px).with_refresh_hz(pr.refresh_hz).with_frame_code(code),
            clock.clone(),
        ))),
        ProjectorDriver::Window => Some(Box::new(vilcap_projector::WindowProjector::new(
            vilcap_projector::WindowConfig::new("projector", monitor_choice(pr.monitor.as_deref())).with_refresh_hz(pr.refresh_hz).with_frame_code(code),
            clock.clone(),
        ))),
    })
}

/// The rig's `monitor`: an index into the X server's monitors (`"1"`), or a monitor's
/// name (`"HDMI-1"`); none is the first monitor. The window takes the monitor's size; a
/// pattern of another size is refused when shown.
fn monitor_choice(monitor: Option<&str>) -> vilcap_projector::MonitorChoice {
    match monitor {
        None => vilcap_projector::MonitorChoice::Index(0),
        Some(m) => m.trim().parse().map_or_else(|_| vilcap_projector::MonitorChoice::Name(m.to_string()), vilcap_projector::MonitorChoice::Index),
    }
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
            CameraDriver::V4l => cameras.push(crate::real_cameras::v4l(spec, &clock)?),
        }
    }
    Ok(RealDevices { pan_tilt, projector, cameras, sim: Some(sims.handles) })
}

#[cfg(test)]
mod tests {
    use super::monitor_choice;
    use vilcap_projector::MonitorChoice;

    #[test]
    fn a_rigs_monitor_is_an_index_or_a_name_and_none_is_the_first() {
        assert_eq!(monitor_choice(None), MonitorChoice::Index(0));
        assert_eq!(monitor_choice(Some("1")), MonitorChoice::Index(1));
        assert_eq!(monitor_choice(Some(" 2 ")), MonitorChoice::Index(2));
        assert_eq!(monitor_choice(Some("HDMI-1")), MonitorChoice::Name("HDMI-1".into()));
    }
}
