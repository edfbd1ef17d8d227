//! Intrinsics YAML: round trips through both formats, a file OpenCV's FileStorage wrote
//! (with the calibration sample's extra keys) loading and undistorting as the original and
//! as OpenCV's `undistortPoints`, and each refusal naming the file and the key.

use crate::{read_opencv_yaml, read_ros_yaml, write_opencv_yaml, write_ros_yaml, CalibrateError};
use opencv::core::{FileStorage, Mat, Point2d, TermCriteria, Vector};
use opencv::prelude::*;
use std::path::PathBuf;
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

fn lens(model: DistortionModel) -> CameraIntrinsics {
    let distortion_coefficients = match model {
        DistortionModel::PlumbBob => vec![-0.123_456_789_012_345_6, 0.051_234_567_890_123, 1.234_567e-3, -5.678_901e-4, -0.012_345_678_9],
        DistortionModel::RationalPolynomial => vec![0.213_4, -0.061_2, 8.1e-4, -3.3e-4, 0.011_7, 0.301_9, -0.052_8, 0.020_1],
    };
    CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: 1024,
        image_height_px: 768,
        fx_px: 1_103.123_456_789_012_3,
        fy_px: 1_101.987_654_321_098_7,
        cx_px: 511.765_432_101_234_5,
        cy_px: 383.246_813_579_246_8,
        distortion_model: model,
        distortion_coefficients,
        camera_from_world: Pose::IDENTITY,
    }
}

/// A file path in a fresh temporary directory, removed when the value is dropped.
struct TempPath {
    _dir: tempfile::TempDir,
    path: PathBuf,
}

impl std::ops::Deref for TempPath {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.path
    }
}

impl AsRef<std::path::Path> for TempPath {
    fn as_ref(&self) -> &std::path::Path {
        &self.path
    }
}

fn temp(name: &str) -> TempPath {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    TempPath { _dir: dir, path }
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

fn assert_close(a: &CameraIntrinsics, b: &CameraIntrinsics) {
    assert_eq!((a.image_width_px, a.image_height_px, a.distortion_model), (b.image_width_px, b.image_height_px, b.distortion_model));
    assert_eq!(a.distortion_coefficients.len(), b.distortion_coefficients.len());
    let pairs = [(a.fx_px, b.fx_px), (a.fy_px, b.fy_px), (a.cx_px, b.cx_px), (a.cy_px, b.cy_px)];
    for (x, y) in pairs.into_iter().chain(a.distortion_coefficients.iter().copied().zip(b.distortion_coefficients.iter().copied())) {
        assert!(close(x, y), "{x} vs {y}: {a:?} vs {b:?}");
    }
    assert_eq!(a.camera_from_world, b.camera_from_world);
    assert_eq!(a.format_version, b.format_version);
}

/// The error's message, asserting it is an `InvalidInput` naming `path` and `key`.
fn refusal(result: Result<CameraIntrinsics, CalibrateError>, path: &std::path::Path, key: &str) -> String {
    let e = result.expect_err("should be refused");
    assert!(matches!(e, CalibrateError::InvalidInput { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains(&path.display().to_string()), "no file in {msg:?}");
    assert!(msg.contains(key), "no key {key:?} in {msg:?}");
    msg
}

/// What OpenCV's calibration sample writes, through OpenCV's own FileStorage: its extra
/// keys, then `camera_matrix` (`k`: rows × cols) and `distortion_coefficients` (`d`, as
/// `d_rows` rows), each left out when `None`; `extra` an additional integer key.
fn write_sample(path: &std::path::Path, k: Option<(i32, i32, &[f64])>, d: Option<(i32, &[f64])>, extra: Option<&str>) {
    let mut fs = FileStorage::new(path, opencv::core::FileStorage_WRITE, "").unwrap();
    fs.write_str("calibration_time", "Sun Dec 20 12:00:00 2026").unwrap();
    fs.write_i32("nframes", 25).unwrap();
    fs.write_i32("image_width", 1024).unwrap();
    fs.write_i32("image_height", 768).unwrap();
    fs.write_i32("board_width", 9).unwrap();
    fs.write_i32("board_height", 6).unwrap();
    fs.write_f64("square_size", 0.025).unwrap();
    fs.write_i32("flags", 0).unwrap();
    if let Some((rows, cols, k)) = k {
        fs.write_mat("camera_matrix", &Mat::new_rows_cols_with_data(rows, cols, k).unwrap()).unwrap();
    }
    if let Some((rows, d)) = d {
        fs.write_mat("distortion_coefficients", &Mat::new_rows_cols_with_data(rows, d.len() as i32 / rows, d).unwrap()).unwrap();
    }
    fs.write_f64("avg_reprojection_error", 0.1834).unwrap();
    let per_view: Vec<f64> = (0..25).map(|i| 0.15 + 0.001 * f64::from(i)).collect();
    fs.write_mat("per_view_reprojection_errors", &Mat::new_rows_cols_with_data(25, 1, &per_view).unwrap()).unwrap();
    if let Some(key) = extra {
        fs.write_i32(key, 1).unwrap();
    }
    fs.release().unwrap();
}

fn k_of(c: &CameraIntrinsics) -> Vec<f64> {
    vec![c.fx_px, 0.0, c.cx_px, 0.0, c.fy_px, c.cy_px, 0.0, 0.0, 1.0]
}

#[test]
fn ros_round_trip_is_bit_exact() {
    for model in [DistortionModel::PlumbBob, DistortionModel::RationalPolynomial] {
        let (truth, path) = (lens(model), temp(&format!("ros-{model:?}.yaml")));
        write_ros_yaml(&path, "narrow_stereo", &truth).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("camera_name: narrow_stereo") && text.contains("projection_matrix:"), "{text}");
        assert_eq!(read_ros_yaml(&path).unwrap(), truth, "{text}");
    }
}

#[test]
fn reads_what_camera_calibration_parsers_writes() {
    let path = temp("ros-parsers.yaml");
    std::fs::write(
        &path,
        "image_width: 640\nimage_height: 480\ncamera_name: narrow_stereo\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [430.15, 0, 311.71, 0, 430.50, 221.06, 0, 0, 1]\n\
         distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.363528, 0.099978, 0.004069, -0.000519, 0]\n\
         rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n\
         projection_matrix:\n  rows: 3\n  cols: 4\n  data: [337.21, 0, 304.76, 0, 0, 387.69, 218.40, 0, 0, 0, 1, 0]\n",
    )
    .unwrap();
    let c = read_ros_yaml(&path).unwrap();
    assert_eq!((c.image_width_px, c.image_height_px, c.fx_px, c.cy_px), (640, 480, 430.15, 221.06));
    assert_eq!(c.distortion_model, DistortionModel::PlumbBob);
    assert_eq!(c.distortion_coefficients, vec![-0.363528, 0.099978, 0.004069, -0.000519, 0.0]);
}

#[test]
fn opencv_round_trip() {
    for model in [DistortionModel::PlumbBob, DistortionModel::RationalPolynomial] {
        let (truth, path) = (lens(model), temp(&format!("opencv-{model:?}.yml")));
        write_opencv_yaml(&path, &truth).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("%YAML") && text.contains("camera_matrix: !!opencv-matrix"), "{text}");
        assert_close(&read_opencv_yaml(&path).unwrap(), &truth);
    }
}

#[test]
fn an_opencv_written_file_loads_and_undistorts_identically() {
    for model in [DistortionModel::PlumbBob, DistortionModel::RationalPolynomial] {
        let (truth, path) = (lens(model), temp(&format!("opencv-sample-{model:?}.yml")));
        let k = k_of(&truth);
        // calibrateCamera's own shape for the coefficients is a row; the sample writes it as is.
        write_sample(&path, Some((3, 3, &k)), Some((1, &truth.distortion_coefficients)), None);
        let loaded = read_opencv_yaml(&path).unwrap();
        assert_close(&loaded, &truth);

        let pixels: Vec<[f64; 2]> = (0..9).flat_map(|i| (0..7).map(move |j| [1023.0 * f64::from(i) / 8.0, 767.0 * f64::from(j) / 6.0])).collect();
        let src: Vector<Point2d> = pixels.iter().map(|p| Point2d::new(p[0], p[1])).collect();
        let mut dst = Vector::<Point2d>::new();
        let km = Mat::new_rows_cols_with_data(3, 3, &k).unwrap();
        let dm = Mat::new_rows_cols_with_data(1, truth.distortion_coefficients.len() as i32, &truth.distortion_coefficients).unwrap();
        let criteria = TermCriteria::new(opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS, 1000, 1e-12).unwrap();
        opencv::calib3d::undistort_points_iter(&src, &mut dst, &km, &dm, &Mat::default(), &Mat::default(), criteria).unwrap();
        let mut worst: f64 = 0.0;
        for (p, cv) in pixels.iter().zip(dst.iter()) {
            let (a, b) = (loaded.undistort(*p, None).unwrap(), truth.undistort(*p, None).unwrap());
            assert!(close(a[0], b[0]) && close(a[1], b[1]), "{p:?}: {a:?} vs {b:?}");
            worst = worst.max((a[0] - cv.x).abs()).max((a[1] - cv.y).abs());
        }
        assert!(worst < 1e-6, "{model:?}: OpenCV's undistortPoints differs by {worst} (normalised)");
    }
}

#[test]
fn opencv_column_coefficients_are_accepted() {
    let (truth, path) = (lens(DistortionModel::RationalPolynomial), temp("opencv-column.yml"));
    write_sample(&path, Some((3, 3, &k_of(&truth))), Some((8, &truth.distortion_coefficients)), None);
    assert_close(&read_opencv_yaml(&path).unwrap(), &truth);
}

#[test]
fn opencv_refusals_name_the_file_and_the_key() {
    let truth = lens(DistortionModel::PlumbBob);
    let (k, d) = (k_of(&truth), truth.distortion_coefficients.clone());

    let path = temp("opencv-unknown-key.yml");
    write_sample(&path, Some((3, 3, &k)), Some((1, &d)), Some("focal_lenght"));
    let msg = refusal(read_opencv_yaml(&path), &path, "focal_lenght");
    assert!(msg.contains("not a key"), "{msg}");

    let path = temp("opencv-wrong-size.yml");
    write_sample(&path, Some((2, 3, &k[..6])), Some((1, &d)), None);
    let msg = refusal(read_opencv_yaml(&path), &path, "camera_matrix");
    assert!(msg.contains("2×3"), "{msg}");

    let path = temp("opencv-missing.yml");
    write_sample(&path, None, Some((1, &d)), None);
    let msg = refusal(read_opencv_yaml(&path), &path, "camera_matrix");
    assert!(msg.contains("missing"), "{msg}");

    let path = temp("opencv-missing-distortion.yml");
    write_sample(&path, Some((3, 3, &k)), None, None);
    refusal(read_opencv_yaml(&path), &path, "distortion_coefficients");

    let path = temp("opencv-coefficient-count.yml");
    write_sample(&path, Some((3, 3, &k)), Some((1, &d[..4])), None);
    let msg = refusal(read_opencv_yaml(&path), &path, "distortion_coefficients");
    assert!(msg.contains("4 coefficients"), "{msg}");

    let path = temp("opencv-skew.yml");
    let mut skewed = k.clone();
    skewed[1] = 0.5;
    write_sample(&path, Some((3, 3, &skewed)), Some((1, &d)), None);
    refusal(read_opencv_yaml(&path), &path, "camera_matrix");

    let path = temp("opencv-not-a-matrix.yml");
    std::fs::write(&path, "%YAML:1.0\n---\nimage_width: 1024\nimage_height: 768\ncamera_matrix: 3\ndistortion_coefficients: 5\n").unwrap();
    refusal(read_opencv_yaml(&path), &path, "camera_matrix");
}

fn ros_text(model: &str, coefficients: &str, camera_matrix: &str, extra: &str) -> String {
    format!(
        "image_width: 1024\nimage_height: 768\ncamera_name: cam\n{camera_matrix}distortion_model: {model}\n\
         distortion_coefficients:\n  rows: 1\n  cols: {}\n  data: [{coefficients}]\n{extra}",
        coefficients.split(',').count()
    )
}

const K3: &str = "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [1100, 0, 512, 0, 1100, 384, 0, 0, 1]\n";

#[test]
fn ros_refusals_name_the_file_and_the_key() {
    let five = "-0.1, 0.05, 0.001, -0.0005, -0.01";
    let path = temp("ros-ok.yaml");
    std::fs::write(&path, ros_text("plumb_bob", five, K3, "")).unwrap();
    read_ros_yaml(&path).unwrap();

    let path = temp("ros-unknown-key.yaml");
    std::fs::write(&path, ros_text("plumb_bob", five, K3, "focal_lenght: 3\n")).unwrap();
    refusal(read_ros_yaml(&path), &path, "focal_lenght");

    let path = temp("ros-unknown-matrix-key.yaml");
    std::fs::write(&path, ros_text("plumb_bob", five, "camera_matrix:\n  rows: 3\n  cols: 3\n  dt: d\n  data: [1100, 0, 512, 0, 1100, 384, 0, 0, 1]\n", "")).unwrap();
    refusal(read_ros_yaml(&path), &path, "dt");

    let path = temp("ros-wrong-size.yaml");
    std::fs::write(&path, ros_text("plumb_bob", five, "camera_matrix:\n  rows: 2\n  cols: 3\n  data: [1100, 0, 512, 0, 1100, 384]\n", "")).unwrap();
    let msg = refusal(read_ros_yaml(&path), &path, "camera_matrix");
    assert!(msg.contains("2×3"), "{msg}");

    let path = temp("ros-rows-cols-data.yaml");
    std::fs::write(&path, ros_text("plumb_bob", five, "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [1100, 0, 512, 0, 1100, 384, 0, 0]\n", "")).unwrap();
    refusal(read_ros_yaml(&path), &path, "camera_matrix");

    let path = temp("ros-projection-size.yaml");
    std::fs::write(&path, ros_text("plumb_bob", five, K3, "projection_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n")).unwrap();
    refusal(read_ros_yaml(&path), &path, "projection_matrix");

    let path = temp("ros-missing.yaml");
    std::fs::write(&path, ros_text("plumb_bob", five, "", "")).unwrap();
    let msg = refusal(read_ros_yaml(&path), &path, "camera_matrix");
    assert!(msg.contains("missing"), "{msg}");

    let path = temp("ros-unknown-model.yaml");
    std::fs::write(&path, ros_text("equidistant", "0.1, 0.01, 0.001, 0.0001", K3, "")).unwrap();
    let msg = refusal(read_ros_yaml(&path), &path, "distortion_model");
    assert!(msg.contains("equidistant"), "{msg}");

    let path = temp("ros-coefficient-count.yaml");
    std::fs::write(&path, ros_text("rational_polynomial", five, K3, "")).unwrap();
    let msg = refusal(read_ros_yaml(&path), &path, "distortion_coefficients");
    assert!(msg.contains("5 coefficients"), "{msg}");
}
