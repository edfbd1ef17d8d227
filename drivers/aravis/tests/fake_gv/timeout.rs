//! A grab that times out is typed, and the frame it gave up on, arriving late, is
//! never handed to the next grab as its own.

use crate::fake::FakeCamera;
use crate::support::{active, config, loopback};
use std::time::{Duration, Instant};
use vilcap_api::{Camera, Roi};
use vilcap_aravis::AravisError;

#[test]
fn a_late_frame_is_skipped_not_passed_off_as_the_next_one() {
    let fake = FakeCamera::start(loopback(6), None);
    let mut cam = active(config(&fake));
    cam.set_roi(Roi { x: 0, y: 0, width: 64, height: 64 }).unwrap();
    cam.start_stream().unwrap();
    assert_eq!(cam.grab(f64::NAN).unwrap_err().cause(), "limit", "a NaN timeout");
    let first = cam.grab(5.0).unwrap().meta.sequence_number;

    match cam.grab_typed(0.0) {
        Err(AravisError::FrameTimeout { after_secs, .. }) => assert_eq!(after_secs, 0.0),
        other => panic!("a zero timeout: {other:?}"),
    }
    let e = cam.grab(0.0).unwrap_err();
    assert_eq!(e.cause(), "timeout");
    // Wait (bounded) until the frames given up on have arrived.
    let deadline = Instant::now() + Duration::from_secs(10);
    while cam.stream_statistics().unwrap().aravis_completed < 2 {
        assert!(Instant::now() < deadline, "the late frames never arrived");
        std::thread::sleep(Duration::from_millis(5));
    }
    let stats = cam.stream_statistics().unwrap();
    let late = stats.aravis_completed - 1;
    let next = cam.grab(5.0).unwrap();
    let stats = cam.stream_statistics().unwrap();
    assert_eq!(stats.timeouts, 2);
    assert_eq!(stats.stale_discarded, late, "{stats:?}");
    // The two timed-out triggers may have merged into one frame (the fake latches one
    // software trigger per tick); the next frame is after all of them.
    assert_eq!(next.meta.sequence_number, first + late + 1, "{stats:?}");
    cam.stop_stream().unwrap();
}
