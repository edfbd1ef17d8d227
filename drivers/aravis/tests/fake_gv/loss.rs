//! The fake's packet loss is random (unseeded) and never resent: over N grabs every
//! incomplete frame must come back as its typed error, none silently dropped and no
//! damaged data as a frame.

use crate::fake::FakeCamera;
use crate::support::{active, config, is_fake_picture, loopback};
use std::time::Instant;
use vilcap_api::{Camera, PixelFormat, Roi};
use vilcap_aravis::AravisError;

#[test]
fn every_incomplete_frame_is_a_typed_error_and_every_frame_is_whole() {
    let started = Instant::now();
    // 3 % of the stream packets lost; a 256 × 64 Mono8 frame is a few packets.
    let fake = FakeCamera::start(loopback(4), Some(30.0));
    let mut cam = active(config(&fake));
    cam.set_pixel_format(PixelFormat::Mono8).unwrap();
    cam.set_roi(Roi { x: 0, y: 0, width: 256, height: 64 }).unwrap();
    cam.set_exposure_secs(0.01).unwrap();
    cam.start_stream().unwrap();

    // Past the fake's 16-bit frame id wrap (it starts at 65401): ids must still grow.
    const N: u64 = 150;
    let (mut ok, mut incomplete, mut timeouts) = (0u64, 0u64, 0u64);
    let mut last_sequence = 0;
    for i in 0..N {
        match cam.grab_typed(5.0) {
            Ok(frame) => {
                assert!(is_fake_picture(&frame, 10_000, 0), "grab {i}: damaged data returned as a frame");
                assert!(
                    frame.meta.sequence_number > last_sequence,
                    "grab {i}: id {} after {last_sequence}",
                    frame.meta.sequence_number
                );
                last_sequence = frame.meta.sequence_number;
                ok += 1;
            }
            Err(AravisError::IncompleteFrame { .. }) => incomplete += 1,
            // Every packet of one frame lost: nothing arrives, the trigger times out.
            Err(AravisError::FrameTimeout { .. }) => timeouts += 1,
            Err(e) => panic!("grab {i}: untyped outcome {e}"),
        }
    }
    let stats = cam.stream_statistics().unwrap();
    eprintln!(
        "loss: {ok} whole, {incomplete} incomplete, {timeouts} timed out of {N} in {:?}; {stats:?}",
        started.elapsed()
    );
    assert_eq!(ok + incomplete + timeouts, N);
    assert!(incomplete > 0, "3 % loss over {N} frames and no incomplete frame");
    assert!(ok > 0);
    assert!(last_sequence > 65535, "the 16-bit id wrap was not crossed ({last_sequence})");
    // Aravis's own books agree: each buffer it failed was surfaced, each it completed delivered.
    assert_eq!(stats.aravis_failures, incomplete, "{stats:?}");
    assert_eq!(stats.aravis_completed, ok, "{stats:?}");
    assert_eq!((stats.frames, stats.incomplete, stats.timeouts), (ok, incomplete, timeouts));
    assert_eq!(stats.aravis_underruns, 0);
    cam.stop_stream().unwrap();
}

#[test]
fn an_induced_lost_packet_gives_its_typed_error() {
    // Half the stream packets lost: a frame of several packets is almost never whole.
    let fake = FakeCamera::start(loopback(5), Some(500.0));
    let mut cam = active(config(&fake));
    cam.set_pixel_format(PixelFormat::Mono8).unwrap();
    cam.set_roi(Roi { x: 0, y: 0, width: 512, height: 64 }).unwrap();
    cam.start_stream().unwrap();
    let mut seen = None;
    for _ in 0..20 {
        // Through the trait, as the engine sees it.
        match cam.grab(5.0) {
            Err(e) if e.to_string().contains("incomplete") => {
                seen = Some(e);
                break;
            }
            Err(e) if e.cause() == "timeout" => continue,
            Err(e) => panic!("not the lost-packet error: {e}"),
            Ok(frame) => assert!(is_fake_picture(&frame, 10_000, 0), "damaged data returned as a frame"),
        }
    }
    let e = seen.expect("no incomplete frame in 20 grabs at 50 % packet loss");
    assert_eq!(e.cause(), "transport");
    assert!(e.is_link_loss(), "the engine suspends the pose and retries it");
    cam.stop_stream().unwrap();
}
