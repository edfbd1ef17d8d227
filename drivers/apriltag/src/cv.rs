//! The few conversions between the crate's types and OpenCV's: the camera matrix and
//! distortion of a `CameraIntrinsics`, points, and rotation vectors.

use crate::error::AprilTagError;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use opencv::core::{Mat, Point2d, Point3d, Vector};
use opencv::prelude::*;
use vilcap_scene::calibration::CameraIntrinsics;

/// K and the distortion coefficients (OpenCV's order, 5 or 8 of them) of a checked
/// calibration. Both use OpenCV's pixel convention, as `CameraIntrinsics` does.
pub(crate) struct CvCamera {
    pub camera_matrix: Mat,
    pub distortion: Vector<f64>,
}

impl CvCamera {
    pub fn new(intrinsics: &CameraIntrinsics) -> Result<CvCamera, AprilTagError> {
        intrinsics.validate().map_err(|f| AprilTagError::InvalidIntrinsics { reason: f.to_string() })?;
        let k = intrinsics;
        let camera_matrix = Mat::from_slice_2d(&[[k.fx_px, 0.0, k.cx_px], [0.0, k.fy_px, k.cy_px], [0.0, 0.0, 1.0]]).map_err(AprilTagError::opencv("Mat::from_slice_2d"))?;
        Ok(CvCamera {
            camera_matrix,
            distortion: Vector::from_slice(&k.distortion_coefficients),
        })
    }
}

pub(crate) fn points3(points: &[Point3<f64>]) -> Vector<Point3d> {
    points.iter().map(|p| Point3d::new(p.x, p.y, p.z)).collect()
}

pub(crate) fn points2(points: &[[f64; 2]]) -> Vector<Point2d> {
    points.iter().map(|p| Point2d::new(p[0], p[1])).collect()
}

/// The three values of a 3 × 1 (or 1 × 3) CV_64F result.
fn vec3(m: &Mat, what: &'static str) -> Result<Vector3<f64>, AprilTagError> {
    let v = m.data_typed::<f64>().map_err(AprilTagError::opencv(what))?;
    match v {
        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
        _ => Err(AprilTagError::OpenCv {
            operation: what,
            message: format!("expected 3 values, found {}", v.len()),
        }),
    }
}

/// `p_camera = R(rvec) p_board + tvec` as an isometry; Rodrigues' rotation vector is
/// nalgebra's scaled axis.
pub(crate) fn isometry_from_rt(rvec: &Mat, tvec: &Mat) -> Result<Isometry3<f64>, AprilTagError> {
    let r = vec3(rvec, "rvec")?;
    let t = vec3(tvec, "tvec")?;
    Ok(Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_scaled_axis(r),
    ))
}
