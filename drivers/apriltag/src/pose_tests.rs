//! The pose solver on exact projections: the pose comes back, too few tags give none,
//! the lens's distortion is used, and a tag that does not fit is dropped.

use crate::board::Board;
use crate::pose::{estimate_board_pose, PoseConfig, TagObservation};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

fn board() -> Board {
    Board { rows: 3, cols: 4, tag_size_m: 0.04, tag_spacing_m: 0.01, first_id: 0 }
}

/// The twin-like camera: 1024 × 768, f = 1100 px, a barrel lens with some decentring.
fn intrinsics(distortion: Vec<f64>) -> CameraIntrinsics {
    let model = if distortion.len() == 8 { DistortionModel::RationalPolynomial } else { DistortionModel::PlumbBob };
    CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: 1024,
        image_height_px: 768,
        fx_px: 1100.0,
        fy_px: 1098.0,
        cx_px: 515.0,
        cy_px: 380.5,
        distortion_model: model,
        distortion_coefficients: distortion,
        camera_from_world: Pose::IDENTITY,
    }
}

fn lens() -> Vec<f64> {
    vec![-0.12, 0.09, 3e-4, -2e-4, -0.02]
}

/// The board's centre 0.5 m ahead and a little off the axis, tilted 30° and −35°.
fn camera_from_board() -> Isometry3<f64> {
    let [w, h] = board().extent_m();
    let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 30f64.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), (-35f64).to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4);
    let centre = Isometry3::from_parts(Translation3::new(0.03, -0.02, 0.5), tilt);
    centre * Isometry3::translation(-w / 2.0, -h / 2.0, 0.0)
}

/// Every tag's corners projected exactly through `k` (the calibration type's own model).
fn observe(board: &Board, k: &CameraIntrinsics, pose: &Isometry3<f64>, ids: impl Iterator<Item = u32>) -> Vec<TagObservation> {
    ids.map(|id| {
        let corners = board.tag_corners_m(id).unwrap();
        TagObservation { id, corners_px: corners.map(|c| k.project(&(pose * c)).map(|p| [p.x, p.y]).unwrap()) }
    })
    .collect()
}

/// Rotation (rad) and translation (m) between two poses.
fn errors(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    ((a.rotation * b.rotation.inverse()).angle(), (a.translation.vector - b.translation.vector).norm())
}

#[test]
fn an_exact_projection_gives_the_pose_back() {
    let (board, truth) = (board(), camera_from_board());
    for k in [intrinsics(lens()), intrinsics(vec![-0.1, 0.05, 1e-4, 2e-4, 0.0, 0.02, 0.01, 0.005]), intrinsics(vec![0.0; 5])] {
        let seen = observe(&board, &k, &truth, board.tag_ids());
        let est = estimate_board_pose(&board, &seen, &k, &PoseConfig::default()).unwrap().expect("a pose");
        let (rot_rad, t_m) = errors(&est.camera_from_board, &truth);
        assert!(rot_rad < 1e-6 && t_m < 1e-6, "rotation {rot_rad} rad, translation {t_m} m ({:?})", k.distortion_coefficients);
        assert!(est.residual_rms_px < 1e-6 && est.residual_max_px < 1e-5, "{est:?}");
        assert_eq!(est.tag_ids, (0..12).collect::<Vec<_>>());
        assert!(est.rejected_tag_ids.is_empty());
    }
}

#[test]
fn too_few_tags_give_no_pose() {
    let (board, truth, k) = (board(), camera_from_board(), intrinsics(lens()));
    let config = PoseConfig::default();
    let two = observe(&board, &k, &truth, [0, 7].into_iter());
    assert_eq!(estimate_board_pose(&board, &two, &k, &config).unwrap(), None);
    assert_eq!(estimate_board_pose(&board, &[], &k, &config).unwrap(), None);
    // Tags of another board, and a tag seen twice, do not count.
    let mut mixed = observe(&board, &k, &truth, [0, 7, 11].into_iter());
    mixed.push(TagObservation { id: 40, corners_px: mixed[0].corners_px });
    mixed.push(TagObservation { id: 11, corners_px: mixed[1].corners_px });
    assert_eq!(estimate_board_pose(&board, &mixed, &k, &config).unwrap(), None);
    // Three distinct tags are enough by default, and the pose is exact.
    let three = observe(&board, &k, &truth, [0, 7, 11].into_iter());
    let est = estimate_board_pose(&board, &three, &k, &config).unwrap().expect("a pose");
    let (rot_rad, t_m) = errors(&est.camera_from_board, &truth);
    assert!(rot_rad < 1e-6 && t_m < 1e-6, "{rot_rad} rad {t_m} m");
    assert_eq!(est.tags_used(), 3);
}

#[test]
fn the_distortion_is_honoured() {
    let (board, truth, k) = (board(), camera_from_board(), intrinsics(lens()));
    let seen = observe(&board, &k, &truth, board.tag_ids());
    let pinhole = CameraIntrinsics { distortion_coefficients: vec![0.0; 5], ..k.clone() };
    let right = estimate_board_pose(&board, &seen, &k, &PoseConfig::default()).unwrap().unwrap();
    // A generous outlier gate, so that every tag stays and the fits compare alike.
    let config = PoseConfig { outlier_tag_rms_px: 100.0, ..PoseConfig::default() };
    let wrong = estimate_board_pose(&board, &seen, &pinhole, &config).unwrap().unwrap();
    let (rot_right, t_right) = errors(&right.camera_from_board, &truth);
    let (rot_wrong, t_wrong) = errors(&wrong.camera_from_board, &truth);
    eprintln!("without distortion: {:.4}° {:.3} mm, residual {:.3} px", rot_wrong.to_degrees(), t_wrong * 1e3, wrong.residual_rms_px);
    assert!(rot_right < 1e-6 && t_right < 1e-6);
    // Measurably worse: far beyond the bench's bounds (0.1°, 1 mm) in one or the other,
    // and a residual that shows it.
    assert!(rot_wrong.to_degrees() > 0.1 || t_wrong > 1e-3, "{rot_wrong} rad, {t_wrong} m");
    assert!(wrong.residual_rms_px > 0.2, "{}", wrong.residual_rms_px);
}

#[test]
fn a_tag_that_does_not_fit_is_dropped() {
    let (board, truth, k) = (board(), camera_from_board(), intrinsics(lens()));
    let mut seen = observe(&board, &k, &truth, board.tag_ids());
    for c in &mut seen[5].corners_px {
        c[0] += 6.0;
        c[1] -= 4.0;
    }
    let est = estimate_board_pose(&board, &seen, &k, &PoseConfig::default()).unwrap().unwrap();
    assert_eq!(est.rejected_tag_ids, vec![5]);
    assert_eq!(est.tags_used(), 11);
    let (rot_rad, t_m) = errors(&est.camera_from_board, &truth);
    assert!(rot_rad < 1e-6 && t_m < 1e-6, "{rot_rad} rad {t_m} m");
}

#[test]
fn bad_settings_and_calibrations_are_refused() {
    let (board, k) = (board(), intrinsics(lens()));
    let err = estimate_board_pose(&board, &[], &k, &PoseConfig { min_tags: 0, ..PoseConfig::default() }).unwrap_err();
    assert!(err.to_string().contains("min_tags"), "{err}");
    let bad = CameraIntrinsics { distortion_coefficients: vec![0.1; 3], ..k };
    let err = estimate_board_pose(&board, &[], &bad, &PoseConfig::default()).unwrap_err();
    assert!(matches!(err, crate::AprilTagError::InvalidIntrinsics { .. }), "{err}");
}
