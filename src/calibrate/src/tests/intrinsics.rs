//! `calibrate_intrinsics`: exact synthetic corners recover the model, the refusals, and
//! a few twin-rendered views through the detector.

use crate::{calibrate_intrinsics, projection_error, CalibrateError, ImageSize, LensModel, MIN_CORNERS_PER_VIEW, MIN_VIEWS};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use vilcap_apriltag::twin_board::{pose_camera_intrinsics, TwinBoardCamera};
use vilcap_apriltag::{frame_to_gray, tag_observations, Board, CornerRefinement, Detector, DetectorConfig, TagObservation};
use vilcap_scene::calibration::CameraIntrinsics;

const SIZE: ImageSize = ImageSize { width_px: 1024, height_px: 768 };

fn board() -> Board {
    Board { rows: 3, cols: 4, tag_size_m: 0.04, tag_spacing_m: 0.01, first_id: 0 }
}

/// View `i` of a fixed, well-spread set: tilted up to 35° about both axes, turned in its
/// plane, 0.42–0.62 m away, its centre off-axis towards the image's corners and edges.
fn pose(board: &Board, i: usize) -> Isometry3<f64> {
    let t = i as f64;
    let [w, h] = board.extent_m();
    let z = 0.42 + 0.2 * ((t * 0.37).fract());
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 35f64.to_radians() * (t * 2.1).sin())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 35f64.to_radians() * (t * 1.3 + 0.5).cos())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7 * t);
    // Centre offsets as fractions of the half field of view at that distance.
    let (fx, fy) = (0.3 * (t * 0.9).cos(), 0.25 * (t * 1.7).sin());
    let centre = Translation3::new(fx * z * 512.0 / 1100.0, fy * z * 384.0 / 1100.0, z);
    Isometry3::from_parts(centre, r) * Isometry3::translation(-w / 2.0, -h / 2.0, 0.0)
}

fn exact_view(board: &Board, truth: &CameraIntrinsics, pose: &Isometry3<f64>) -> Vec<TagObservation> {
    board
        .tag_ids()
        .map(|id| TagObservation { id, corners_px: board.tag_corners_m(id).unwrap().map(|c| truth.project(&(pose * c)).map(|p| [p.x, p.y]).unwrap()) })
        .collect()
}

#[test]
fn exact_corners_recover_the_model() {
    let (board, truth) = (board(), pose_camera_intrinsics());
    let views: Vec<_> = (0..14).map(|i| exact_view(&board, &truth, &pose(&board, i))).collect();
    let fit = calibrate_intrinsics(&board, &views, SIZE, LensModel::PlumbBob).unwrap();
    let k = &fit.intrinsics;
    assert!((k.fx_px / truth.fx_px - 1.0).abs() < 1e-6 && (k.fy_px / truth.fy_px - 1.0).abs() < 1e-6, "{k:?}");
    assert!((k.cx_px - truth.cx_px).abs() < 1e-6 * truth.fx_px && (k.cy_px - truth.cy_px).abs() < 1e-6 * truth.fy_px, "{k:?}");
    for (e, t) in k.distortion_coefficients.iter().zip(&truth.distortion_coefficients) {
        assert!((e - t).abs() < 1e-4, "{:?} vs {:?}", k.distortion_coefficients, truth.distortion_coefficients);
    }
    assert!(fit.rms_px < 1e-3, "single-precision points only: {}", fit.rms_px);
    assert_eq!(fit.view_rms_px.len(), 14);
    assert_eq!(fit.corners_used(), 14 * 48);
    for (i, p) in fit.camera_from_board.iter().enumerate() {
        assert!((p.translation.vector - pose(&board, i).translation.vector).norm() < 1e-6, "view {i}");
    }
    assert!(fit.covered.image_fraction > 0.5, "{}", fit.covered.image_fraction);
    let e = projection_error(&truth, k, &fit.covered, 8.0).unwrap();
    assert!(e.max_px < 1e-3, "{e:?}");
}

#[test]
fn fixing_k3_holds_it_at_zero() {
    let board = board();
    let truth = CameraIntrinsics { distortion_coefficients: vec![-0.12, 0.09, 3e-4, -2e-4, 0.0], ..pose_camera_intrinsics() };
    let views: Vec<_> = (0..10).map(|i| exact_view(&board, &truth, &pose(&board, i))).collect();
    let fit = calibrate_intrinsics(&board, &views, SIZE, LensModel::PlumbBobFixedK3).unwrap();
    assert_eq!(fit.intrinsics.distortion_coefficients[4], 0.0);
    assert!((fit.intrinsics.fx_px / truth.fx_px - 1.0).abs() < 1e-6);
}

#[test]
fn too_few_views_or_corners_and_bad_corners_are_refused() {
    let (board, truth) = (board(), pose_camera_intrinsics());
    let mut views: Vec<_> = (0..MIN_VIEWS).map(|i| exact_view(&board, &truth, &pose(&board, i))).collect();
    assert_eq!(
        calibrate_intrinsics(&board, &views[..MIN_VIEWS - 1], SIZE, LensModel::PlumbBob),
        Err(CalibrateError::TooFewViews { found: MIN_VIEWS - 1, need: MIN_VIEWS })
    );
    // Three tags, two of them seen twice: only one tag's corners are usable.
    let mut sparse = views[2][..3].to_vec();
    sparse.push(sparse[0].clone());
    sparse.push(sparse[1].clone());
    sparse.push(TagObservation { id: 99, corners_px: [[10.0, 10.0]; 4] });
    views[2] = sparse;
    assert_eq!(
        calibrate_intrinsics(&board, &views, SIZE, LensModel::PlumbBob),
        Err(CalibrateError::TooFewCorners { view: 2, found: 4, need: MIN_CORNERS_PER_VIEW })
    );
    views[2] = exact_view(&board, &truth, &pose(&board, 2));
    views[3][1].corners_px[2][0] = f64::NAN;
    assert!(matches!(calibrate_intrinsics(&board, &views, SIZE, LensModel::PlumbBob), Err(CalibrateError::InvalidInput { input, .. }) if input == "views[3] tag 1"));
    views[3] = exact_view(&board, &truth, &pose(&board, 3));
    views[4][0].corners_px[0] = [2000.0, 10.0];
    assert!(matches!(calibrate_intrinsics(&board, &views, SIZE, LensModel::PlumbBob), Err(CalibrateError::InvalidInput { .. })));
    views[4] = exact_view(&board, &truth, &pose(&board, 4));
    let tiny = ImageSize { width_px: 0, height_px: 768 };
    assert!(matches!(calibrate_intrinsics(&board, &views, tiny, LensModel::PlumbBob), Err(CalibrateError::InvalidInput { input, .. }) if input == "image_size"));
}

/// Eight twin views (photon, read and dark noise, PSF, vignetting, the real lens) through
/// the detector: the calibration lands near the truth. The bench judges the tight bounds
/// on many more views.
#[test]
fn twin_views_calibrate_close_to_the_truth() {
    let board = board();
    let camera = TwinBoardCamera::new(&board, 2).unwrap();
    let mut detector = Detector::new(&DetectorConfig { quad_decimate: 1.0, refine_edges: true, ..DetectorConfig::default() }).unwrap();
    let views: Vec<Vec<TagObservation>> = (0..8)
        .map(|i| {
            let frame = camera.frame(&pose(&board, i), 100 + i as u64, i as u64).unwrap();
            let gray = frame_to_gray(&frame).unwrap();
            tag_observations(&detector.detect(&gray).unwrap(), &gray, &CornerRefinement::default(), 8.0).unwrap()
        })
        .collect();
    let fit = calibrate_intrinsics(&board, &views, SIZE, LensModel::PlumbBob).unwrap();
    let (k, truth) = (&fit.intrinsics, pose_camera_intrinsics());
    assert!((k.fx_px / truth.fx_px - 1.0).abs() < 0.01 && (k.fy_px / truth.fy_px - 1.0).abs() < 0.01, "{k:?}");
    assert!(((k.cx_px - truth.cx_px).powi(2) + (k.cy_px - truth.cy_px).powi(2)).sqrt() < 5.0, "{k:?}");
    assert!(fit.rms_px < 0.5, "{}", fit.rms_px);
    assert!(fit.corners_used() >= 8 * 40);
}
