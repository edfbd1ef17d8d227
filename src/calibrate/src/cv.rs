//! The few conversions between nalgebra / plain arrays and OpenCV's types this crate
//! needs. `calibrateCamera` works in single precision internally (it converts every
//! point to `CV_32F`), so the points go in as `f32`: 6e-5 px at 1000 px, far below any
//! corner's noise.

use crate::error::CalibrateError;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use opencv::core::{Mat, Point2f, Point3f, Vector};
use opencv::prelude::*;

pub(crate) fn points3f(points: &[Point3<f64>]) -> Vector<Point3f> {
    points.iter().map(|p| Point3f::new(p.x as f32, p.y as f32, p.z as f32)).collect()
}

pub(crate) fn points2f(points: &[[f64; 2]]) -> Vector<Point2f> {
    points.iter().map(|p| Point2f::new(p[0] as f32, p[1] as f32)).collect()
}

/// The values of a CV_64F matrix, row-major.
pub(crate) fn values(m: &Mat, what: &'static str) -> Result<Vec<f64>, CalibrateError> {
    let m = if m.is_continuous() { m.clone() } else { m.try_clone().map_err(CalibrateError::opencv(what))? };
    Ok(m.data_typed::<f64>().map_err(CalibrateError::opencv(what))?.to_vec())
}

fn vec3(m: &Mat, what: &'static str) -> Result<Vector3<f64>, CalibrateError> {
    match values(m, what)?.as_slice() {
        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
        v => Err(CalibrateError::OpenCv { operation: what, message: format!("expected 3 values, found {}", v.len()) }),
    }
}

/// `p_camera = R(rvec) p_board + tvec`; Rodrigues' rotation vector is nalgebra's scaled axis.
pub(crate) fn isometry_from_rt(rvec: &Mat, tvec: &Mat) -> Result<Isometry3<f64>, CalibrateError> {
    let (r, t) = (vec3(rvec, "rvec")?, vec3(tvec, "tvec")?);
    Ok(Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(r)))
}
