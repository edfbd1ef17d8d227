//! The rig's real cameras: a `[[cameras]]` entry as the driver's configuration.

use std::path::PathBuf;
use std::sync::Arc;

use vilcap_api::{Camera, Clock, DeviceError, PixelFormat};
use vilcap_scene::rig::CameraSpec;

/// A GigE Vision / GenICam camera: `address` is its device id or IP (none: the first
/// one discovery finds). Nothing is opened until the engine configures it.
pub fn aravis(spec: &CameraSpec, clock: &Arc<dyn Clock>) -> Box<dyn Camera> {
    let mut config = vilcap_aravis::AravisConfig::new(spec.name.clone(), spec.address.clone());
    config.pedestal_counts = spec.pedestal_counts;
    Box::new(vilcap_aravis::AravisCamera::new(config, clock.clone()))
}

/// A V4L2 camera at the device node `address` (e.g. `/dev/video0`). The rig file states
/// no dB per gain unit for V4L2 devices, so gain stays where the device has it (0 dB is
/// accepted, any other gain refused by the driver, naming why).
pub fn v4l(spec: &CameraSpec, clock: &Arc<dyn Clock>) -> Result<Box<dyn Camera>, DeviceError> {
    let device = spec.address.as_ref().map(PathBuf::from).ok_or_else(|| DeviceError::Unsupported {
        device: spec.name.clone(),
        what: "a V4L2 camera needs `address`: its device node, e.g. /dev/video0".into(),
    })?;
    let mut config = vilcap_v4l::V4lConfig::new(spec.name.clone(), device);
    config.pedestal_counts = spec.pedestal_counts;
    Ok(Box::new(vilcap_v4l::V4lCamera::new(config, clock.clone())))
}

/// The format a rig's camera names, by its interface name (`mono16`, `bayer-rggb16`…).
fn pixel_format(spec: &CameraSpec) -> Result<PixelFormat, DeviceError> {
    let name = spec.pixel_formats.first().ok_or_else(|| DeviceError::Unsupported {
        device: spec.name.clone(),
        what: "a still camera needs `pixel_formats` to name the format its files decode to".into(),
    })?;
    PixelFormat::from_name(name).ok_or_else(|| DeviceError::Unsupported {
        device: spec.name.clone(),
        what: format!("pixel format {name:?} is none of {}", PixelFormat::ALL.map(|f| f.name()).join(", ")),
    })
}

/// A tethered still camera writing into the folder `address`: each grab takes the next
/// complete file, checked against the set exposure. Gains are ISO relative to ISO 100.
pub fn still_folder(spec: &CameraSpec, clock: &Arc<dyn Clock>) -> Result<Box<dyn Camera>, DeviceError> {
    let dir = spec.address.as_ref().map(PathBuf::from).ok_or_else(|| DeviceError::Unsupported {
        device: spec.name.clone(),
        what: "a still camera needs `address`: the folder its files arrive in".into(),
    })?;
    let mut watch = vilcap_still::WatchOptions::default();
    watch.load.camera_name = spec.name.clone();
    watch.load.pedestal_counts = spec.pedestal_counts;
    let base_iso = watch.load.base_iso;
    let iso = |db: f64| base_iso * 10f64.powf(db / 20.0);
    let config = vilcap_still::FolderCameraConfig {
        name: spec.name.clone(),
        dir,
        sensor_size: (spec.width_px, spec.height_px),
        pixel_format: pixel_format(spec)?,
        exposure_range_secs: (spec.exposure_min_secs, spec.exposure_max_secs),
        iso_range: (iso(spec.gain_min_db), iso(spec.gain_max_db)),
        exposure_tolerance: vilcap_still::ExposureTolerance::default(),
        assume_set_exposure: false,
        watch,
    };
    Ok(Box::new(vilcap_still::FolderCamera::new(config, clock.clone())))
}

#[cfg(test)]
mod tests {
    use vilcap_api::{CameraRead, PanTiltPosition, VirtualClock, WireLog};
    use vilcap_scene::rig::{CameraDriver, LoadedRig, RigFile};

    fn sim_rig() -> RigFile {
        LoadedRig::from_embedded(crate::embedded::SIM_RIG_NAME, crate::embedded::SIM_RIG, crate::embedded::SIM_CALIBRATION).expect("the embedded rig loads").rig
    }

    fn build(rig: &RigFile) -> Result<crate::real_devices::RealDevices, vilcap_api::DeviceError> {
        let clock: std::sync::Arc<dyn vilcap_api::Clock> = std::sync::Arc::new(VirtualClock::new());
        crate::real_devices::build(rig, 1, PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, clock, WireLog::disabled())
    }

    #[test]
    fn a_still_camera_in_the_rig_watches_its_folder_at_the_rigs_size() {
        let dir = tempfile::tempdir().unwrap();
        let mut rig = sim_rig();
        rig.cameras[0].driver = CameraDriver::Still;
        rig.cameras[0].address = Some(dir.path().display().to_string());
        let devices = build(&rig).expect("a still camera builds");
        let spec = &rig.cameras[0];
        assert_eq!(devices.cameras[0].sensor_size(), (spec.width_px, spec.height_px));
        assert_eq!(devices.cameras[0].exposure_range_secs(), (spec.exposure_min_secs, spec.exposure_max_secs));
    }

    #[test]
    fn a_still_camera_without_a_folder_or_with_an_unknown_format_is_refused_by_name() {
        let mut rig = sim_rig();
        rig.cameras[0].driver = CameraDriver::Still;
        let e = build(&rig).err().expect("no folder").to_string();
        assert!(e.contains("address") && e.contains(&rig.cameras[0].name), "{e}");
        rig.cameras[0].address = Some("/tmp".into());
        rig.cameras[0].pixel_formats = vec!["yuv422".into()];
        let e = build(&rig).err().expect("unknown format").to_string();
        assert!(e.contains("yuv422"), "{e}");
    }

    #[test]
    fn aravis_and_v4l2_cameras_build_without_opening_and_a_v4l2_camera_needs_its_node() {
        let mut rig = sim_rig();
        rig.cameras[0].driver = CameraDriver::Aravis;
        rig.cameras[0].address = Some("127.0.0.1".into());
        assert!(build(&rig).is_ok());
        rig.cameras[0].driver = CameraDriver::V4l;
        rig.cameras[0].address = Some("/dev/video-none".into());
        let devices = build(&rig).expect("a V4L2 camera builds without opening its node");
        assert!(!devices.cameras[0].is_streaming());
        rig.cameras[0].address = None;
        let e = build(&rig).err().expect("no device node").to_string();
        assert!(e.contains("address") && e.contains("V4L2") && e.contains(&rig.cameras[0].name), "{e}");
    }

    /// The window opens nothing until the engine configures it, so a rig naming it builds
    /// on a machine without a display; the window's own tests run it under Xvfb.
    #[test]
    fn a_rig_with_the_fullscreen_window_builds_without_opening_it() {
        let mut rig = sim_rig();
        rig.projector.driver = vilcap_scene::rig::ProjectorDriver::Window;
        let devices = build(&rig).expect("the window projector builds");
        assert!(devices.projector.is_blank());
    }
}
