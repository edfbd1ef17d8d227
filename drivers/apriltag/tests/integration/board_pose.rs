//! The whole image path: a tilted board rendered by the twin (lens with distortion,
//! box filter, PSF, sensor noise) → `AprilTagTracker` → a pose within the bench's bounds.

use crate::board_image::{camera_from_board, frame, pose_errors, twin_board_camera};
use crate::common::board_3x4;
use vilcap_api::FiducialTracker;
use vilcap_apriltag::{
    frame_to_gray, tag_observations, AprilTagTracker, CornerRefinement, Detector, TrackerConfig,
    DETECTOR_CORNER_BIAS_PX,
};

#[test]
fn a_tilted_twin_board_gives_its_pose_within_bounds() {
    let board = board_3x4();
    let cam = twin_board_camera(&board);
    let truth = camera_from_board(&board, [0.035, -0.025, 0.5], 32.0, -27.0, 20.0);
    let frame = frame(&cam, &truth, 11);
    let mut tracker = AprilTagTracker::new("tracker", &board, &cam.intrinsics, &TrackerConfig::default()).unwrap();
    let est = tracker.estimate(&frame).unwrap().expect("a pose");
    let (rot_deg, t_mm) = pose_errors(&est.camera_from_board, &truth);
    eprintln!("rotation {rot_deg:.4}°, translation {t_mm:.3} mm, residual {:.3} px, tags {}", est.residual_rms_px, est.tags_used());
    assert_eq!(est.tags_used(), 12, "{est:?}");
    assert!(rot_deg <= 0.1 && t_mm <= 1.0, "rotation {rot_deg}°, translation {t_mm} mm");
    assert!(est.residual_rms_px < 0.3, "{}", est.residual_rms_px);
    // Through the API: the camera is the rig's origin here, so the rig pose is the same.
    let pose = tracker.board_pose(&frame).unwrap().expect("a pose");
    assert_eq!(pose.tags_seen, 12);
    assert!(pose_errors(&pose.world_from_board, &truth).0 <= 0.1);
}

/// Corner errors against the truth on a few twin images, by refinement: the numbers
/// behind the tracker's default (printed with `--nocapture`). On anti-aliased images
/// libapriltag's corners are unbiased: the 1/8 px of `board_detect.rs` belongs to
/// aliased renders and is not to be corrected on a camera's images.
#[test]
fn detector_corners_are_unbiased_on_twin_images() {
    let board = board_3x4();
    let cam = twin_board_camera(&board);
    let config = TrackerConfig::default();
    assert_eq!(config.corners, CornerRefinement::Detector { bias_px: 0.0 });
    let mut detector = Detector::new(&config.detector).unwrap();
    let methods = [
        ("detector (default)", config.corners.clone()),
        ("detector + 1/8 px", CornerRefinement::Detector { bias_px: DETECTOR_CORNER_BIAS_PX }),
        ("cornerSubPix", CornerRefinement::SubPix { window_cells: 0.6, max_half_window_px: 8 }),
    ];
    // (sum of squares, sum of errors per axis, count) per method.
    let mut stats = vec![(0.0f64, [0.0f64; 2], 0usize); methods.len()];
    let views = [(0.0, 0.0, 0.0, 0.0), (35.0, -30.0, 15.0, 0.06), (-38.0, 25.0, -70.0, -0.07), (20.0, 38.0, 160.0, 0.02)];
    for (k, (tx, ty, roll, dx)) in views.into_iter().enumerate() {
        let truth = camera_from_board(&board, [dx, 0.02, 0.5], tx, ty, roll);
        let gray = frame_to_gray(&frame(&cam, &truth, k as u64)).unwrap();
        let found = detector.detect(&gray).unwrap();
        assert_eq!(found.len(), 12);
        for ((_, method), s) in methods.iter().zip(&mut stats) {
            for o in tag_observations(&found, &gray, method, 8.0).unwrap() {
                for (c, seen) in board.tag_corners_m(o.id).unwrap().iter().zip(o.corners_px) {
                    let want = cam.intrinsics.project(&(truth * c)).unwrap();
                    let e = [seen[0] - want.x, seen[1] - want.y];
                    s.0 += e[0] * e[0] + e[1] * e[1];
                    s.1[0] += e[0];
                    s.1[1] += e[1];
                    s.2 += 1;
                }
            }
        }
    }
    let summary: Vec<(f64, [f64; 2])> = stats.iter().map(|s| ((s.0 / s.2 as f64).sqrt(), s.1.map(|v| v / s.2 as f64))).collect();
    for ((name, _), (rms, mean)) in methods.iter().zip(&summary) {
        eprintln!("{name}: corner RMS {rms:.3} px, mean ({:+.3}, {:+.3}) px", mean[0], mean[1]);
    }
    let (rms, mean) = summary[0];
    assert!(mean.iter().all(|m| m.abs() < 0.04), "default corners biased: {mean:?}");
    assert!(rms < 0.2, "default corner RMS {rms}");
    assert!(summary[1].1.iter().all(|m| (m - 0.125).abs() < 0.04), "the 1/8 px shows as a bias here");
    assert!(summary[2].0 < 0.3, "cornerSubPix works: {:?}", summary[2]);
}
