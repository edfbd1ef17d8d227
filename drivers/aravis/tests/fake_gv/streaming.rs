//! Done-when: N frames from the fake camera with increasing ids, the ROI's size, and
//! the set exposure in the metadata (and reaching the device: the fake's picture
//! brightens with it).

use crate::fake::FakeCamera;
use crate::support::{active, config, is_fake_picture, loopback};
use std::time::Instant;
use vilcap_api::{Camera, CameraRead, Clock, PixelFormat, Roi, WallClock};

#[test]
fn frames_come_in_order_with_the_rois_size_and_the_exposure_set() {
    let started = Instant::now();
    let fake = FakeCamera::start(loopback(2), None);
    let mut cam = active(config(&fake));
    assert_eq!(cam.pixel_formats(), vec![PixelFormat::Mono8, PixelFormat::Mono16]);
    let roi = Roi { x: 24, y: 16, width: 320, height: 240 };
    cam.set_pixel_format(PixelFormat::Mono8).unwrap();
    cam.set_roi(roi).unwrap();
    cam.set_gain_db(0.0).unwrap();
    cam.set_exposure_secs(0.02).unwrap();
    assert_eq!(cam.settings().roi, roi);
    assert_eq!(cam.settings().exposure_secs, 0.02);
    cam.start_stream().unwrap();
    assert!(cam.is_streaming());

    const N: usize = 12;
    let clock = WallClock::new();
    let mut previous: Option<vilcap_api::FrameMeta> = None;
    for i in 0..N {
        let before = clock.now();
        let frame = cam.grab(5.0).unwrap_or_else(|e| panic!("grab {i}: {e}"));
        let m = &frame.meta;
        assert_eq!((m.width, m.height), (roi.width, roi.height), "frame {i}");
        assert_eq!(frame.samples.len(), (roi.width * roi.height) as usize);
        assert_eq!(m.exposure_secs, 0.02, "frame {i}");
        assert_eq!(m.gain_db, 0.0);
        assert_eq!((m.pixel_format, m.bit_depth), (PixelFormat::Mono8, 8));
        assert_eq!(m.camera, "fake");
        assert!(m.exposure_start >= before && m.received >= m.exposure_start, "frame {i}: {m:?}");
        assert!(m.device_timestamp_secs.is_some());
        if let Some(p) = &previous {
            // One trigger, one frame: the device's ids run on without a gap.
            assert_eq!(m.sequence_number, p.sequence_number + 1, "frame {i}");
            assert!(m.device_timestamp_secs > p.device_timestamp_secs, "frame {i}");
        }
        assert!(is_fake_picture(&frame, 20_000, 0), "frame {i} is not the fake's picture at 20 ms");
        previous = Some(frame.meta);
    }

    // An exposure set while streaming applies from the next frame on.
    cam.set_exposure_secs(0.01).unwrap();
    let frame = cam.grab(5.0).unwrap();
    assert_eq!(frame.meta.exposure_secs, 0.01);
    assert!(is_fake_picture(&frame, 10_000, 0), "the fake's picture at 10 ms");

    let stats = cam.stream_statistics().unwrap();
    assert_eq!((stats.frames, stats.incomplete, stats.timeouts, stats.stale_discarded), (N as u64 + 1, 0, 0, 0));
    assert_eq!(stats.priming, 1, "one priming frame opened the GigE stream");
    assert_eq!(stats.aravis_completed, N as u64 + 1);
    cam.stop_stream().unwrap();
    assert!(!cam.is_streaming());
    let inactive = cam.deactivate().unwrap_or_else(|f| panic!("deactivate: {}", f.error));
    let info = inactive.finalize().unwrap_or_else(|f| panic!("finalize: {}", f.error));
    assert_eq!((info.driver.as_str(), info.serial.as_str()), ("aravis", fake.serial.as_str()));
    eprintln!("streaming: {N}+1 frames in {:?}", started.elapsed());
}
