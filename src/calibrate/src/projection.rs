//! How far an estimated camera model is from the true one, in the only terms that
//! matter to its users: each pixel's true ray (through the true model's inverse),
//! projected with the estimate, lands how far from the pixel? Compared over a pixel grid
//! inside the area the calibration's corners covered, since outside it no fit is
//! constrained. Needs the truth, so it is the twin's figure, not a field procedure.
//!
//! Two forms. [`projection_error`] compares in the true camera frame as it stands.
//! [`projection_error_up_to_rotation`] first turns the estimated camera frame by the
//! rotation that best aligns the rays: a principal-point error δ and a turn of the
//! camera by δ/f look alike in every image to first order, so a calibration from images
//! cannot pin the camera frame's rotation better than its principal point, and whatever
//! turn it picks is absorbed by the camera's extrinsics (`camera_from_world`, solved from
//! the same kind of images). What remains is the model's error that no pose can hide:
//! the one that moves pixels relative to one another.

use crate::coverage::CoveredArea;
use crate::error::CalibrateError;
use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};
use vilcap_scene::calibration::CameraIntrinsics;

#[derive(Debug, Clone, PartialEq)]
pub struct ProjectionError {
    pub max_px: f64,
    pub rms_px: f64,
    /// The grid pixel where the error is largest.
    pub worst_pixel_px: [f64; 2],
    pub samples: usize,
}

/// A grid pixel and its true ray `(x/z, y/z, 1)`.
type PixelRay = ([f64; 2], Vector3<f64>);

/// The grid pixels inside `area` and their true rays.
fn true_rays(truth: &CameraIntrinsics, estimate: &CameraIntrinsics, area: &CoveredArea, step_px: f64) -> Result<Vec<PixelRay>, CalibrateError> {
    if !(step_px.is_finite() && step_px >= 1.0) {
        return Err(CalibrateError::invalid("step_px", format!("{step_px}: must be at least 1 pixel")));
    }
    for (name, k) in [("truth", truth), ("estimate", estimate)] {
        k.validate().map_err(|f| CalibrateError::invalid(name, f.to_string()))?;
    }
    let [x0, y0, x1, y1] = area.bounds_px();
    let mut rays = Vec::new();
    let mut y = (y0 / step_px).ceil() * step_px;
    while y <= y1 {
        let mut x = (x0 / step_px).ceil() * step_px;
        while x <= x1 {
            if area.contains([x, y]) {
                let n = truth
                    .undistort([x, y], None)
                    .map_err(|e| CalibrateError::Unphysical { quantity: "undistorted pixel", reason: e.to_string() })?;
                rays.push(([x, y], Vector3::new(n[0], n[1], 1.0)));
            }
            x += step_px;
        }
        y += step_px;
    }
    if rays.is_empty() {
        return Err(CalibrateError::invalid("area", "no grid pixel lies inside the covered area"));
    }
    Ok(rays)
}

/// Each ray, turned by `rotation`, through `estimate`: its pixel's offset.
fn offsets(estimate: &CameraIntrinsics, rays: &[PixelRay], rotation: &UnitQuaternion<f64>) -> Result<Vec<[f64; 2]>, CalibrateError> {
    rays.iter()
        .map(|(p, ray)| {
            let q = estimate
                .project(&Point3::from(rotation * ray))
                .ok_or_else(|| CalibrateError::Unphysical { quantity: "projection", reason: format!("pixel ({}, {})'s ray is behind the estimated camera", p[0], p[1]) })?;
            Ok([q.x - p[0], q.y - p[1]])
        })
        .collect()
}

fn summarise(rays: &[PixelRay], offsets: &[[f64; 2]]) -> ProjectionError {
    let (mut max_px, mut sum2, mut worst) = (0.0f64, 0.0, [f64::NAN; 2]);
    for ((p, _), d) in rays.iter().zip(offsets) {
        let e2 = d[0] * d[0] + d[1] * d[1];
        if e2.sqrt() > max_px {
            max_px = e2.sqrt();
            worst = *p;
        }
        sum2 += e2;
    }
    ProjectionError { max_px, rms_px: (sum2 / rays.len() as f64).sqrt(), worst_pixel_px: worst, samples: rays.len() }
}

/// The error of `estimate` against `truth` over the pixels of a grid of pitch `step_px`
/// (on whole pixels from 0) that lie inside `area`, in the true camera frame.
pub fn projection_error(truth: &CameraIntrinsics, estimate: &CameraIntrinsics, area: &CoveredArea, step_px: f64) -> Result<ProjectionError, CalibrateError> {
    let rays = true_rays(truth, estimate, area, step_px)?;
    Ok(summarise(&rays, &offsets(estimate, &rays, &UnitQuaternion::identity())?))
}

/// Gauss–Newton steps of the aligning rotation (each a few hundredths of the last).
const ALIGN_ITERATIONS: usize = 6;
/// Numeric Jacobian step of the rotation, radians (≈ 1e-3 px at f ≈ 1000 px).
const ALIGN_STEP_RAD: f64 = 1e-6;

/// As [`projection_error`], after turning the estimated camera frame by the rotation that
/// minimises the squared offsets (see the module's notes); returns that rotation too
/// (`ray_estimate = rotation · ray_true`).
pub fn projection_error_up_to_rotation(
    truth: &CameraIntrinsics,
    estimate: &CameraIntrinsics,
    area: &CoveredArea,
    step_px: f64,
) -> Result<(ProjectionError, UnitQuaternion<f64>), CalibrateError> {
    let rays = true_rays(truth, estimate, area, step_px)?;
    let mut rotation = UnitQuaternion::identity();
    for _ in 0..ALIGN_ITERATIONS {
        let base = offsets(estimate, &rays, &rotation)?;
        let moved: Vec<Vec<[f64; 2]>> = (0..3)
            .map(|axis| offsets(estimate, &rays, &(UnitQuaternion::from_scaled_axis(Vector3::ith(axis, ALIGN_STEP_RAD)) * rotation)))
            .collect::<Result<_, _>>()?;
        let (mut jtj, mut jtr) = (Matrix3::zeros(), Vector3::zeros());
        for (k, r) in base.iter().enumerate() {
            for c in 0..2 {
                let j = Vector3::from_fn(|a, _| (moved[a][k][c] - r[c]) / ALIGN_STEP_RAD);
                jtj += j * j.transpose();
                jtr += j * r[c];
            }
        }
        let step = jtj.try_inverse().ok_or_else(|| CalibrateError::Unphysical { quantity: "aligning rotation", reason: "singular normal equations".into() })? * jtr;
        rotation = UnitQuaternion::from_scaled_axis(-step) * rotation;
    }
    Ok((summarise(&rays, &offsets(estimate, &rays, &rotation)?), rotation))
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_scene::calibration::{DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

    fn lens() -> CameraIntrinsics {
        CameraIntrinsics {
            format_version: INTRINSICS_FORMAT_VERSION,
            image_width_px: 1024,
            image_height_px: 768,
            fx_px: 1100.0,
            fy_px: 1098.0,
            cx_px: 514.2,
            cy_px: 381.9,
            distortion_model: DistortionModel::PlumbBob,
            distortion_coefficients: vec![-0.12, 0.09, 3e-4, -2e-4, -0.02],
            camera_from_world: Pose::IDENTITY,
        }
    }

    #[test]
    fn a_model_against_itself_is_exact_and_a_shifted_one_is_off_by_the_shift() {
        let k = lens();
        let area = CoveredArea::from_points(&[[0.0, 0.0], [1023.0, 0.0], [1023.0, 767.0], [0.0, 767.0]], 1024, 768);
        let same = projection_error(&k, &k, &area, 32.0).unwrap();
        assert!(same.max_px < 1e-8, "{same:?}");
        assert_eq!(same.samples, 32 * 24);
        let shifted = CameraIntrinsics { cx_px: k.cx_px + 0.25, ..k.clone() };
        let e = projection_error(&k, &shifted, &area, 32.0).unwrap();
        assert!((e.max_px - 0.25).abs() < 1e-8 && (e.rms_px - 0.25).abs() < 1e-8, "{e:?}");
        assert!(projection_error(&k, &k, &area, 0.5).is_err());
    }

    /// A principal-point shift is almost a turn of the camera: aligned, little is left;
    /// a turned estimate aligns back exactly; a focal error cannot be turned away.
    #[test]
    fn alignment_removes_a_turn_but_not_a_scale() {
        let k = lens();
        let area = CoveredArea::from_points(&[[0.0, 0.0], [1023.0, 0.0], [1023.0, 767.0], [0.0, 767.0]], 1024, 768);
        let (same, r) = projection_error_up_to_rotation(&k, &k, &area, 32.0).unwrap();
        assert!(same.max_px < 1e-8 && r.angle() < 1e-12, "{same:?}");
        let shifted = CameraIntrinsics { cx_px: k.cx_px + 0.25, ..k.clone() };
        let (e, r) = projection_error_up_to_rotation(&k, &shifted, &area, 32.0).unwrap();
        assert!(e.max_px < 0.05 && (r.angle() - 0.25 / k.fx_px).abs() < 0.1 * 0.25 / k.fx_px, "{e:?} {}", r.angle());
        let scaled = CameraIntrinsics { fx_px: k.fx_px * 1.001, fy_px: k.fy_px * 1.001, ..k.clone() };
        let (e, _) = projection_error_up_to_rotation(&k, &scaled, &area, 32.0).unwrap();
        assert!(e.max_px > 0.4, "{e:?}");
    }
}
