//! Camera intrinsics to and from the two YAML files other tools write: OpenCV's
//! FileStorage (as OpenCV's calibration sample, `samples/cpp/calibration.cpp`, writes it)
//! and ROS `camera_info` (as `camera_calibration_parsers` writes it).
//!
//! Each reader accepts a named set of keys, those its writer produces, and refuses any
//! other (a misspelt key is an error, not a silently absent value), a matrix of the wrong
//! shape, a camera matrix with skew, and a distortion model other than plumb bob (5
//! coefficients) or rational polynomial (8). Every refusal is a
//! [`CalibrateError::InvalidInput`] whose `input` is `"<file>: <key>"`.
//!
//! The OpenCV file is read and written by OpenCV's own `FileStorage`, so whatever OpenCV
//! accepts (its YAML dialect, `!!opencv-matrix`, any element type) is accepted here. The
//! ROS file is plain YAML, read with serde; its `rectification_matrix` and
//! `projection_matrix` are checked for shape only (a monocular calibration's R is the
//! identity, its P the rectified camera matrix, neither part of `CameraIntrinsics`), and
//! written as the identity and `[K | 0]`.

use crate::cv::values;
use crate::error::CalibrateError;
use opencv::core::{FileNode, FileStorage, Mat, CV_64F};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

/// The top-level keys OpenCV's calibration sample writes (both spellings of the ones it
/// renamed between versions). Only `image_width`, `image_height`, `camera_matrix` and
/// `distortion_coefficients` carry intrinsics; the rest are accepted and ignored.
pub const OPENCV_CALIBRATION_KEYS: &[&str] = &[
    "calibration_time",
    "nframes",
    "nr_of_frames",
    "image_width",
    "image_height",
    "board_width",
    "board_height",
    "square_size",
    "aspect_ratio",
    "flags",
    "calibration_flags",
    "camera_matrix",
    "distortion_coefficients",
    "avg_reprojection_error",
    "per_view_reprojection_errors",
    "extrinsic_parameters",
    "image_points",
    "grid_points",
];

fn refuse(path: &Path, key: &str, reason: impl Into<String>) -> CalibrateError {
    CalibrateError::invalid(format!("{}: {key}", path.display()), reason)
}

fn model_for(count: usize) -> Option<DistortionModel> {
    [DistortionModel::PlumbBob, DistortionModel::RationalPolynomial].into_iter().find(|m| m.coefficient_count() == count)
}

/// K's row-major nine values as a pinhole without skew: `(fx, fy, cx, cy)`.
fn pinhole(path: &Path, key: &str, k: &[f64]) -> Result<(f64, f64, f64, f64), CalibrateError> {
    if k.iter().any(|v| !v.is_finite()) {
        return Err(refuse(path, key, format!("non-finite value in {k:?}")));
    }
    if k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0 {
        return Err(refuse(path, key, format!("not [fx 0 cx; 0 fy cy; 0 0 1] (skew or a scaled last row): {k:?}")));
    }
    Ok((k[0], k[4], k[2], k[5]))
}

fn build(path: &Path, width: u32, height: u32, k: (f64, f64, f64, f64), model: DistortionModel, d: Vec<f64>) -> Result<CameraIntrinsics, CalibrateError> {
    let (fx_px, fy_px, cx_px, cy_px) = k;
    let intrinsics = CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: width,
        image_height_px: height,
        fx_px,
        fy_px,
        cx_px,
        cy_px,
        distortion_model: model,
        distortion_coefficients: d,
        camera_from_world: Pose::IDENTITY,
    };
    intrinsics.validate().map_err(|f| CalibrateError::invalid(path.display().to_string(), f.to_string()))?;
    Ok(intrinsics)
}

fn check_writable(path: &Path, intrinsics: &CameraIntrinsics) -> Result<(), CalibrateError> {
    intrinsics.validate().map_err(|f| CalibrateError::invalid(format!("{}: intrinsics", path.display()), f.to_string()))
}

// ---------------------------------------------------------------- OpenCV FileStorage

/// Writes `intrinsics` as OpenCV FileStorage YAML, through OpenCV: `image_width`,
/// `image_height`, `camera_matrix` (3×3 `CV_64F`) and `distortion_coefficients` (1×5 or
/// 1×8 `CV_64F`), as OpenCV's calibration sample names them.
pub fn write_opencv_yaml(path: impl AsRef<Path>, intrinsics: &CameraIntrinsics) -> Result<(), CalibrateError> {
    let path = path.as_ref();
    check_writable(path, intrinsics)?;
    let cv = |e: opencv::Error| CalibrateError::invalid(path.display().to_string(), format!("OpenCV FileStorage: {e}"));
    let mut fs = FileStorage::new(path, opencv::core::FileStorage_WRITE | opencv::core::FileStorage_FORMAT_YAML, "").map_err(cv)?;
    if !fs.is_opened().map_err(cv)? {
        return Err(CalibrateError::invalid(path.display().to_string(), "OpenCV FileStorage could not open the file for writing"));
    }
    let k = intrinsics.camera_matrix();
    let k: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |c| k[(r, c)])).collect();
    let d = &intrinsics.distortion_coefficients;
    let camera_matrix = Mat::new_rows_cols_with_data(3, 3, &k).map_err(cv)?;
    let distortion = Mat::new_rows_cols_with_data(1, d.len() as i32, d).map_err(cv)?;
    fs.write_i32("image_width", intrinsics.image_width_px as i32).map_err(cv)?;
    fs.write_i32("image_height", intrinsics.image_height_px as i32).map_err(cv)?;
    fs.write_mat("camera_matrix", &camera_matrix).map_err(cv)?;
    fs.write_mat("distortion_coefficients", &distortion).map_err(cv)?;
    fs.release().map_err(cv)
}

fn opencv_size(path: &Path, fs: &FileStorage, key: &str) -> Result<u32, CalibrateError> {
    let cv = |e: opencv::Error| refuse(path, key, format!("OpenCV: {e}"));
    let node = fs.get_node(key).map_err(cv)?;
    if node.is_none().map_err(cv)? {
        return Err(refuse(path, key, "missing"));
    }
    if !node.is_int().map_err(cv)? {
        return Err(refuse(path, key, "not an integer"));
    }
    match node.to_i32().map_err(cv)? {
        v if v > 0 => Ok(v as u32),
        v => Err(refuse(path, key, format!("{v} px: must be positive"))),
    }
}

/// A matrix node's values as `CV_64F`, row-major, with its rows and columns.
fn opencv_matrix(path: &Path, node: &FileNode, key: &str) -> Result<(i32, i32, Vec<f64>), CalibrateError> {
    let cv = |e: opencv::Error| refuse(path, key, format!("not a readable OpenCV matrix: {e}"));
    if node.is_none().map_err(cv)? {
        return Err(refuse(path, key, "missing"));
    }
    if !node.is_map().map_err(cv)? {
        return Err(refuse(path, key, "not an OpenCV matrix (a map with rows, cols, dt and data)"));
    }
    let m = node.mat().map_err(cv)?;
    if m.empty() || m.dims() != 2 || m.channels() != 1 {
        return Err(refuse(path, key, format!("not a single-channel 2-D matrix ({} dims, {} channels)", m.dims(), m.channels())));
    }
    let mut m64 = Mat::default();
    m.convert_to_def(&mut m64, CV_64F).map_err(cv)?;
    let v = values(&m64, "FileNode::mat").map_err(|e| refuse(path, key, e.to_string()))?;
    Ok((m.rows(), m.cols(), v))
}

/// Reads OpenCV FileStorage YAML (as OpenCV's calibration sample writes it) through
/// OpenCV. Refuses a top-level key not in [`OPENCV_CALIBRATION_KEYS`], a missing or
/// malformed `image_width`, `image_height`, `camera_matrix` (3×3, no skew) or
/// `distortion_coefficients` (1×5 / 5×1: plumb bob, 1×8 / 8×1: rational polynomial).
pub fn read_opencv_yaml(path: impl AsRef<Path>) -> Result<CameraIntrinsics, CalibrateError> {
    let path = path.as_ref();
    if let Err(e) = std::fs::metadata(path) {
        return Err(CalibrateError::invalid(path.display().to_string(), e.to_string()));
    }
    let whole = |e: opencv::Error| CalibrateError::invalid(path.display().to_string(), format!("not an OpenCV FileStorage file: {e}"));
    let fs = FileStorage::new(path, opencv::core::FileStorage_READ, "").map_err(whole)?;
    if !fs.is_opened().map_err(whole)? {
        return Err(CalibrateError::invalid(path.display().to_string(), "OpenCV FileStorage could not open it"));
    }
    let root = fs.root_def().map_err(whole)?;
    if !root.is_map().map_err(whole)? {
        return Err(CalibrateError::invalid(path.display().to_string(), "the top level is not a map of keys"));
    }
    for key in root.keys().map_err(whole)? {
        if !OPENCV_CALIBRATION_KEYS.contains(&key.as_str()) {
            return Err(refuse(path, &key, format!("not a key OpenCV's calibration sample writes (accepted: {})", OPENCV_CALIBRATION_KEYS.join(", "))));
        }
    }
    let width = opencv_size(path, &fs, "image_width")?;
    let height = opencv_size(path, &fs, "image_height")?;

    let key = "camera_matrix";
    let node = fs.get_node(key).map_err(|e| refuse(path, key, e.to_string()))?;
    let (rows, cols, k) = opencv_matrix(path, &node, key)?;
    if (rows, cols) != (3, 3) {
        return Err(refuse(path, key, format!("{rows}×{cols}, expected 3×3")));
    }
    let k = pinhole(path, key, &k)?;

    let key = "distortion_coefficients";
    let node = fs.get_node(key).map_err(|e| refuse(path, key, e.to_string()))?;
    let (rows, cols, d) = opencv_matrix(path, &node, key)?;
    if rows != 1 && cols != 1 {
        return Err(refuse(path, key, format!("{rows}×{cols}, expected a row or a column")));
    }
    let model = model_for(d.len())
        .ok_or_else(|| refuse(path, key, format!("{rows}×{cols}: {} coefficients, expected 5 (plumb bob) or 8 (rational polynomial)", d.len())))?;
    if d.iter().any(|v| !v.is_finite()) {
        return Err(refuse(path, key, format!("non-finite value in {d:?}")));
    }
    build(path, width, height, k, model, d)
}

// ---------------------------------------------------------------- ROS camera_info

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RosMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

/// The keys `camera_calibration_parsers` writes; as its reader, a missing
/// `distortion_model` is plumb bob and the name, R and P may be left out.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RosCameraInfo {
    image_width: u32,
    image_height: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    camera_name: Option<String>,
    camera_matrix: RosMatrix,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    distortion_model: Option<String>,
    distortion_coefficients: RosMatrix,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rectification_matrix: Option<RosMatrix>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    projection_matrix: Option<RosMatrix>,
}

fn ros_shape(path: &Path, key: &str, m: &RosMatrix, rows: usize, cols: Option<usize>) -> Result<(), CalibrateError> {
    if m.rows * m.cols != m.data.len() {
        return Err(refuse(path, key, format!("rows × cols = {} × {} but data has {} values", m.rows, m.cols, m.data.len())));
    }
    let cols_ok = cols.is_none_or(|c| c == m.cols);
    if m.rows != rows || !cols_ok {
        let want = cols.map_or(format!("{rows}×N"), |c| format!("{rows}×{c}"));
        return Err(refuse(path, key, format!("{}×{}, expected {want}", m.rows, m.cols)));
    }
    if m.data.iter().any(|v| !v.is_finite()) {
        return Err(refuse(path, key, format!("non-finite value in {:?}", m.data)));
    }
    Ok(())
}

/// ROS `distortion_model` name of a model.
fn ros_model_name(model: DistortionModel) -> &'static str {
    match model {
        DistortionModel::PlumbBob => "plumb_bob",
        DistortionModel::RationalPolynomial => "rational_polynomial",
    }
}

/// Reads ROS `camera_info` YAML (as `camera_calibration_parsers` writes it). Refuses any
/// key but `image_width`, `image_height`, `camera_name`, `camera_matrix`,
/// `distortion_model`, `distortion_coefficients`, `rectification_matrix` and
/// `projection_matrix` (and, inside a matrix, any but `rows`, `cols`, `data`); a matrix
/// whose shape is not 3×3 (K, R), 3×4 (P) or 1×N; a `distortion_model` other than
/// `plumb_bob` (5 coefficients) or `rational_polynomial` (8); a skewed K.
pub fn read_ros_yaml(path: impl AsRef<Path>) -> Result<CameraIntrinsics, CalibrateError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| CalibrateError::invalid(path.display().to_string(), e.to_string()))?;
    let info: RosCameraInfo = serde_yaml_ng::from_str(&text).map_err(|e| CalibrateError::invalid(path.display().to_string(), e.to_string()))?;
    ros_shape(path, "camera_matrix", &info.camera_matrix, 3, Some(3))?;
    let k = pinhole(path, "camera_matrix", &info.camera_matrix.data)?;
    let key = "distortion_model";
    let model = match info.distortion_model.as_deref() {
        None | Some("plumb_bob") => DistortionModel::PlumbBob,
        Some("rational_polynomial") => DistortionModel::RationalPolynomial,
        Some(other) => return Err(refuse(path, key, format!("{other:?}: expected \"plumb_bob\" or \"rational_polynomial\""))),
    };
    let key = "distortion_coefficients";
    ros_shape(path, key, &info.distortion_coefficients, 1, None)?;
    let d = info.distortion_coefficients.data;
    if d.len() != model.coefficient_count() {
        return Err(refuse(path, key, format!("{} coefficients, {} takes {}", d.len(), ros_model_name(model), model.coefficient_count())));
    }
    if let Some(r) = &info.rectification_matrix {
        ros_shape(path, "rectification_matrix", r, 3, Some(3))?;
    }
    if let Some(p) = &info.projection_matrix {
        ros_shape(path, "projection_matrix", p, 3, Some(4))?;
    }
    if info.image_width == 0 || info.image_height == 0 {
        let key = if info.image_width == 0 { "image_width" } else { "image_height" };
        return Err(refuse(path, key, "0 px: must be positive"));
    }
    build(path, info.image_width, info.image_height, k, model, d)
}

/// Writes `intrinsics` as ROS `camera_info` YAML, with `camera_name`, the rectification
/// matrix the identity and the projection matrix `[K | 0]` (a monocular camera's).
/// Values are written in the shortest form that reads back to the same `f64`.
pub fn write_ros_yaml(path: impl AsRef<Path>, camera_name: &str, intrinsics: &CameraIntrinsics) -> Result<(), CalibrateError> {
    let path = path.as_ref();
    check_writable(path, intrinsics)?;
    let (fx, fy, cx, cy) = (intrinsics.fx_px, intrinsics.fy_px, intrinsics.cx_px, intrinsics.cy_px);
    let info = RosCameraInfo {
        image_width: intrinsics.image_width_px,
        image_height: intrinsics.image_height_px,
        camera_name: Some(camera_name.to_string()),
        camera_matrix: RosMatrix { rows: 3, cols: 3, data: vec![fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0] },
        distortion_model: Some(ros_model_name(intrinsics.distortion_model).to_string()),
        distortion_coefficients: RosMatrix { rows: 1, cols: intrinsics.distortion_coefficients.len(), data: intrinsics.distortion_coefficients.clone() },
        rectification_matrix: Some(RosMatrix { rows: 3, cols: 3, data: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] }),
        projection_matrix: Some(RosMatrix { rows: 3, cols: 4, data: vec![fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0] }),
    };
    let text = serde_yaml_ng::to_string(&info).map_err(|e| CalibrateError::invalid(path.display().to_string(), e.to_string()))?;
    std::fs::write(path, text).map_err(|e| CalibrateError::invalid(path.display().to_string(), e.to_string()))
}
