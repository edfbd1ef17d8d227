//! Frames to grey: a linear map from the pedestal to the image's white, per colour site;
//! malformed frames and frames of another size than the calibration are refused.

use vilcap_apriltag::twin_board::pose_camera_intrinsics as intrinsics;
use crate::common::board_3x4;
use vilcap_api::{ClockTime, DeviceError, FiducialTracker, Frame, FrameMeta, PixelFormat};
use vilcap_apriltag::{frame_to_gray, AprilTagError, AprilTagTracker, TrackerConfig};

fn frame(format: PixelFormat, width: u32, height: u32, bit_depth: u32, pedestal: f64, samples: Vec<u16>) -> Frame {
    Frame {
        meta: FrameMeta {
            camera: "test".into(),
            sequence_number: 0,
            exposure_secs: 0.01,
            gain_db: 0.0,
            pixel_format: format,
            bit_depth,
            pedestal_counts: pedestal,
            exposure_start: ClockTime::ZERO,
            device_timestamp_secs: None,
            received: ClockTime::ZERO,
            width,
            height,
        },
        samples,
    }
}

#[test]
fn mono16_maps_pedestal_to_black_and_white_to_250() {
    // 12-bit, pedestal 64: half the image at 64 (black), half at 3064 (white).
    let samples = (0..100u16).map(|k| if k < 50 { 64 } else { 3064 }).collect();
    let gray = frame_to_gray(&frame(PixelFormat::Mono16, 10, 10, 12, 64.0, samples)).unwrap();
    assert_eq!(gray.pixels[..50], [0u8; 50]);
    assert_eq!(gray.pixels[50..], [250u8; 50]);
    // Linear in between: 1564 counts is half of white.
    let samples = (0..100u16).map(|k| if k == 0 { 1564 } else { 3064 }).collect();
    let gray = frame_to_gray(&frame(PixelFormat::Mono16, 10, 10, 12, 64.0, samples)).unwrap();
    assert_eq!(gray.pixels[0], 125);
}

#[test]
fn each_bayer_site_is_scaled_on_its_own() {
    // A white card under a reddish light: R sites at 2000, G at 1000, B at 500 counts.
    let (w, h) = (8u32, 6u32);
    let samples = (0..w * h)
        .map(|k| match ((k / w) % 2, (k % w) % 2) {
            (0, 0) => 2000,
            (1, 1) => 500,
            _ => 1000,
        })
        .collect();
    let gray = frame_to_gray(&frame(PixelFormat::BayerRggb16, w, h, 12, 0.0, samples)).unwrap();
    assert!(gray.pixels.iter().all(|p| *p == 250), "{:?}", gray.pixels);
}

#[test]
fn malformed_frames_are_refused() {
    let err = frame_to_gray(&frame(PixelFormat::Mono16, 10, 10, 12, 0.0, vec![0; 99])).unwrap_err();
    assert!(matches!(err, AprilTagError::InvalidFrame { .. }), "{err}");
    let err = frame_to_gray(&frame(PixelFormat::Mono8, 2, 2, 12, 0.0, vec![0; 4])).unwrap_err();
    assert!(err.to_string().contains("bit depth"), "{err}");
}

#[test]
fn a_frame_of_another_size_than_the_calibration_is_a_device_error() {
    let mut tracker = AprilTagTracker::new("cam0-tracker", &board_3x4(), &intrinsics(), &TrackerConfig::default()).unwrap();
    let err = tracker.board_pose(&frame(PixelFormat::Mono16, 64, 48, 12, 0.0, vec![0; 64 * 48])).unwrap_err();
    assert!(matches!(&err, DeviceError::MalformedReply { device, .. } if device == "cam0-tracker"), "{err}");
    assert!(err.to_string().contains("1024x768"), "{err}");
    // A blank frame of the right size: no tags, no pose, no error.
    let blank = frame(PixelFormat::Mono16, 1024, 768, 12, 64.0, vec![64; 1024 * 768]);
    assert_eq!(tracker.board_pose(&blank).unwrap(), None);
}
