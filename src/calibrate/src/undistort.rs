//! A pixel's ray: the normalised point `(x/z, y/z)` that a model projects onto the pixel,
//! solved by Gauss–Newton on `CameraIntrinsics::project` itself (as the twin's renderer
//! does), so there is one forward model and no separate inverse polynomial to disagree
//! with it.

use crate::error::CalibrateError;
use nalgebra::{Matrix2, Point3, Vector2};
use vilcap_scene::calibration::CameraIntrinsics;

/// The largest reprojection residual an undistorted point may keep, pixels.
pub const UNDISTORT_TOLERANCE_PX: f64 = 1e-9;
const MAX_ITERATIONS: usize = 50;
/// Numeric Jacobian step, normalised units (≈ 1e-3 px at f ≈ 1000 px).
const JACOBIAN_STEP: f64 = 1e-6;

fn project(k: &CameraIntrinsics, n: Vector2<f64>) -> Option<Vector2<f64>> {
    k.project(&Point3::new(n.x, n.y, 1.0)).map(|p| p.coords)
}

/// The normalised point `n` with `intrinsics.project([n, 1]) = pixel_px`, to within
/// [`UNDISTORT_TOLERANCE_PX`]. Refuses a pixel where the model folds over (its Jacobian
/// is not positive) or where the iteration does not converge.
pub fn undistort_px(intrinsics: &CameraIntrinsics, pixel_px: [f64; 2]) -> Result<Vector2<f64>, CalibrateError> {
    let fail = |reason: String| CalibrateError::Unphysical { quantity: "undistorted pixel", reason: format!("({:.3}, {:.3}) px: {reason}", pixel_px[0], pixel_px[1]) };
    let target = Vector2::new(pixel_px[0], pixel_px[1]);
    let mut n = Vector2::new((pixel_px[0] - intrinsics.cx_px) / intrinsics.fx_px, (pixel_px[1] - intrinsics.cy_px) / intrinsics.fy_px);
    for _ in 0..MAX_ITERATIONS {
        let f = project(intrinsics, n).ok_or_else(|| fail("the iterate left the image plane".into()))?;
        let r = f - target;
        if r.norm() < UNDISTORT_TOLERANCE_PX {
            return Ok(n);
        }
        let fx = project(intrinsics, n + Vector2::new(JACOBIAN_STEP, 0.0)).ok_or_else(|| fail("the Jacobian left the image plane".into()))?;
        let fy = project(intrinsics, n + Vector2::new(0.0, JACOBIAN_STEP)).ok_or_else(|| fail("the Jacobian left the image plane".into()))?;
        let jac = Matrix2::from_columns(&[(fx - f) / JACOBIAN_STEP, (fy - f) / JACOBIAN_STEP]);
        if jac.determinant().is_nan() || jac.determinant() <= 0.0 {
            return Err(fail("the distortion folds over here".into()));
        }
        n -= jac.try_inverse().ok_or_else(|| fail("singular Jacobian".into()))? * r;
    }
    Err(fail(format!("no convergence to {UNDISTORT_TOLERANCE_PX} px in {MAX_ITERATIONS} iterations")))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use vilcap_scene::calibration::{DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

    pub(crate) fn lens() -> CameraIntrinsics {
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
    fn undistorted_points_project_back_onto_their_pixels() {
        let k = lens();
        for p in [[0.0, 0.0], [1023.0, 767.0], [514.2, 381.9], [100.0, 700.0]] {
            let n = undistort_px(&k, p).unwrap();
            let q = k.project(&Point3::new(n.x, n.y, 1.0)).unwrap();
            assert!((q.x - p[0]).abs() < 1e-8 && (q.y - p[1]).abs() < 1e-8, "{p:?} → {q:?}");
        }
    }

    #[test]
    fn a_folding_lens_is_refused() {
        let mut k = lens();
        k.distortion_coefficients = vec![-2.0, 0.0, 0.0, 0.0, 0.0];
        assert!(matches!(undistort_px(&k, [0.0, 0.0]), Err(CalibrateError::Unphysical { .. })));
    }
}
