//! The folder-backed camera: the API's compliance suite, and its errors typed as the
//! simulators' are.

use crate::support::*;
use std::path::PathBuf;
use std::sync::Arc;
use vilcap_api::compliance::CameraSuite;
use vilcap_api::{Active, Camera, CameraRead, Clock, DeviceError, PixelFormat, Unconfigured, WallClock};
use vilcap_still::fixtures::{tiff_bytes, FixtureExif, FixtureImage, TiffFixture};
use vilcap_still::{ExposureTolerance, FolderCamera, FolderCameraConfig, ShutterRelease};

const SENSOR: (u32, u32) = (16, 12);

fn config(dir: PathBuf) -> FolderCameraConfig {
    FolderCameraConfig {
        name: "still0".into(),
        dir,
        sensor_size: SENSOR,
        pixel_format: PixelFormat::BayerRggb16,
        exposure_range_secs: (1.0 / 8000.0, 30.0),
        iso_range: (100.0, 1600.0),
        exposure_tolerance: ExposureTolerance::default(),
        assume_set_exposure: false,
        watch: quick_watch(multiplexed()),
    }
}

fn raw(exposure_secs: f64) -> TiffFixture {
    TiffFixture {
        image: FixtureImage::DngCfa12,
        width: SENSOR.0,
        height: SENSOR.1,
        exif: Some(FixtureExif::shot(exposure_secs, 100, 8.0, "2024:05:01 10:00:00", "000")),
    }
}

/// A tether that, on release, exposes (on the clock) and writes the file as tether
/// programs do: under a hidden name, then renamed into place.
struct WritingTether {
    dir: PathBuf,
    clock: Arc<dyn Clock>,
    shots: u32,
    /// Exposure written into the file, when it is to differ from the one set.
    written_exposure_secs: Option<f64>,
}

impl ShutterRelease for WritingTether {
    fn release(&mut self, exposure_secs: f64, _gain_db: f64) -> Result<(), String> {
        self.clock.sleep_secs(exposure_secs);
        self.shots += 1;
        let bytes = tiff_bytes(&raw(self.written_exposure_secs.unwrap_or(exposure_secs))).map_err(|e| e.to_string())?;
        let tmp = self.dir.join(format!(".IMG_{:04}.dng.tmp", self.shots));
        std::fs::write(&tmp, bytes).map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, self.dir.join(format!("IMG_{:04}.dng", self.shots))).map_err(|e| e.to_string())
    }
}

fn camera(dir: &tempfile::TempDir, written_exposure_secs: Option<f64>) -> FolderCamera {
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let tether = WritingTether { dir: dir.path().into(), clock: clock.clone(), shots: 0, written_exposure_secs };
    FolderCamera::new(config(dir.path().into()), clock).with_shutter(Box::new(tether))
}

fn streaming(cam: FolderCamera) -> Active<FolderCamera> {
    let mut cam = Unconfigured::new(cam).configure().unwrap().activate().unwrap();
    cam.start_stream().unwrap();
    cam
}

#[test]
fn the_folder_camera_passes_the_camera_compliance_suite() {
    let dir = tempdir();
    let cam = camera(&dir, None);
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    // The suite's clock only measures; the camera's own wall clock runs alongside it.
    CameraSuite { clock }.run(Box::new(cam)).unwrap();
}

#[test]
fn a_grab_with_no_file_is_a_timeout_device_error() {
    let dir = tempdir();
    // No shutter: files would come from the camera's own intervalometer; none do.
    let mut cam = streaming(FolderCamera::new(config(dir.path().into()), Arc::new(WallClock::new())));
    match cam.grab(0.2).unwrap_err() {
        DeviceError::Timeout { device, operation, after_secs } => {
            assert_eq!(device, "still0");
            assert!(operation.contains(dir.path().to_str().unwrap()), "{operation}");
            assert!(after_secs >= 0.2);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_file_with_another_exposure_than_set_is_a_malformed_reply() {
    let dir = tempdir();
    let mut cam = streaming(camera(&dir, Some(1.0 / 30.0)));
    cam.set_exposure_secs(1.0 / 125.0).unwrap();
    match cam.grab(10.0).unwrap_err() {
        DeviceError::MalformedReply { reply, reason, .. } => {
            assert!(reply.ends_with("IMG_0001.dng"), "{reply}");
            assert!(reason.contains("ExposureTime") && reason.contains("+2.06 stops"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_grabbed_frame_is_cropped_to_the_roi_and_keeps_the_mosaic() {
    let dir = tempdir();
    let mut cam = streaming(camera(&dir, None));
    cam.set_exposure_secs(1.0 / 60.0).unwrap();
    cam.set_roi(vilcap_api::Roi { x: 2, y: 4, width: 6, height: 4 }).unwrap();
    let frame = cam.grab(10.0).unwrap();
    assert_eq!((frame.meta.width, frame.meta.height), (6, 4));
    let full = vilcap_still::fixtures::fixture_samples(&raw(1.0 / 60.0));
    assert_eq!(frame.samples[0], full[(4 * SENSOR.0 + 2) as usize]);
    assert_eq!(frame.samples[6 * 4 - 1], full[(7 * SENSOR.0 + 7) as usize]);
    // An odd offset would start the mosaic on green.
    let err = cam.set_roi(vilcap_api::Roi { x: 1, y: 0, width: 4, height: 4 }).unwrap_err();
    assert_eq!(err.cause(), "unsupported");
    assert_eq!(cam.settings().roi.x, 2, "a refused ROI changes nothing");
}

#[test]
fn a_missing_folder_fails_configure_as_transport() {
    let cam = FolderCamera::new(config("/nonexistent/tether".into()), Arc::new(WallClock::new()));
    let failed = Unconfigured::new(cam).configure().unwrap_err();
    assert_eq!(failed.error.cause(), "transport");
}
