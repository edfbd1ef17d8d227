//! Settings the camera cannot take are refused with typed errors and change nothing.

use crate::fake::FakeCamera;
use crate::support::{active, config, loopback};
use vilcap_api::{Camera, CameraRead, PixelFormat, Roi};
use vilcap_aravis::AravisError;

#[test]
fn settings_the_camera_cannot_take_are_typed_refusals() {
    let fake = FakeCamera::start(loopback(3), None);
    // Discovery works (on loopback it may or may not list the fake: no broadcast).
    vilcap_aravis::discover().unwrap();
    let mut cam = active(config(&fake));
    assert_eq!(cam.sensor_size(), (2048, 2048));
    assert_eq!(cam.exposure_range_secs(), (1e-5, 10.0));
    assert_eq!(cam.gain_range_db(), (0.0, 10.0));
    assert!(!cam.gain_is_db(), "the fake has GainRaw only");
    let before = cam.settings();

    // The fake offers 8-bit Bayer and RGB8 only: no deliverable BayerRG16 or RGB16.
    for format in [PixelFormat::BayerRggb16, PixelFormat::Rgb16] {
        let e = cam.set_pixel_format(format).unwrap_err();
        assert_eq!(e.cause(), "unsupported", "{e}");
        assert!(e.to_string().contains("BayerRG8"), "the refusal lists what the device offers: {e}");
    }
    for (e, what) in [
        (cam.set_exposure_secs(20.0).unwrap_err(), "exposure"),
        (cam.set_exposure_secs(f64::NAN).unwrap_err(), "NaN exposure"),
        (cam.set_gain_db(11.0).unwrap_err(), "gain"),
        (cam.set_roi(Roi { x: 2000, y: 0, width: 64, height: 64 }).unwrap_err(), "roi"),
        (cam.set_roi(Roi { x: 0, y: 0, width: 0, height: 64 }).unwrap_err(), "empty roi"),
    ] {
        assert_eq!(e.cause(), "limit", "{what}: {e}");
    }
    assert!(matches!(cam.grab_typed(1.0), Err(AravisError::WrongState { .. })), "grab before start_stream");
    assert_eq!(cam.settings(), before, "refusals changed a setting");

    cam.start_stream().unwrap();
    let e = cam.set_roi(Roi { x: 0, y: 0, width: 64, height: 64 }).unwrap_err();
    assert_eq!(e.cause(), "wrong-state", "{e}");
    let e = cam.set_pixel_format(PixelFormat::Mono16).unwrap_err();
    assert_eq!(e.cause(), "wrong-state", "{e}");
    cam.check_link().unwrap();
    cam.stop_stream().unwrap();
    // Once stopped, the same requests go through; Mono16 is 16 bits in 16.
    cam.set_pixel_format(PixelFormat::Mono16).unwrap();
    cam.set_roi(Roi { x: 8, y: 4, width: 64, height: 32 }).unwrap();
    cam.start_stream().unwrap();
    let frame = cam.grab(5.0).unwrap();
    assert_eq!((frame.meta.pixel_format, frame.meta.bit_depth), (PixelFormat::Mono16, 16));
    assert_eq!(frame.samples.len(), 64 * 32);
    cam.stop_stream().unwrap();
}
