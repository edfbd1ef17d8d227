//! A pixel's ray: the normalised point `(x/z, y/z)` that the model projects onto the
//! pixel, solved by Gauss–Newton on [`CameraIntrinsics::project`] itself, so there is one
//! forward model and no separate inverse polynomial to disagree with it. The twin's
//! target renderer and the calibration suite both undistort through this.

use super::intrinsics::CameraIntrinsics;
use nalgebra::{Matrix2, Point3, Vector2};

/// The largest reprojection residual an undistorted point may keep, pixels.
pub const UNDISTORT_TOLERANCE_PX: f64 = 1e-9;
const MAX_ITERATIONS: usize = 60;
/// Numeric Jacobian step, normalised units (≈ 10⁻³ px at f ≈ 1000 px).
const JACOBIAN_STEP: f64 = 1e-6;

/// A pixel the model cannot be inverted at.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the lens model cannot be inverted at pixel ({u_px:.3}, {v_px:.3}): {reason}")]
pub struct UndistortError {
    pub u_px: f64,
    pub v_px: f64,
    pub reason: String,
}

impl CameraIntrinsics {
    /// The normalised point `n` with `project([n, 1]) = pixel_px` to within
    /// [`UNDISTORT_TOLERANCE_PX`], from `start` (the pinhole's guess when `None`; a
    /// neighbour's solution converges faster at the image's edges). Refuses a pixel where
    /// the model folds over (its Jacobian is not positive) or the iteration does not
    /// converge.
    pub fn undistort(&self, pixel_px: [f64; 2], start: Option<[f64; 2]>) -> Result<[f64; 2], UndistortError> {
        let fail = |reason: String| UndistortError { u_px: pixel_px[0], v_px: pixel_px[1], reason };
        let project = |n: Vector2<f64>| self.project(&Point3::new(n.x, n.y, 1.0)).map(|p| p.coords);
        let target = Vector2::new(pixel_px[0], pixel_px[1]);
        let pinhole = [(pixel_px[0] - self.cx_px) / self.fx_px, (pixel_px[1] - self.cy_px) / self.fy_px];
        let mut n = Vector2::from(start.unwrap_or(pinhole));
        for _ in 0..MAX_ITERATIONS {
            let f = project(n).ok_or_else(|| fail("the iterate left the image plane".into()))?;
            let r = f - target;
            if r.norm() < UNDISTORT_TOLERANCE_PX {
                return Ok([n.x, n.y]);
            }
            let fx = project(n + Vector2::new(JACOBIAN_STEP, 0.0)).ok_or_else(|| fail("the Jacobian left the image plane".into()))?;
            let fy = project(n + Vector2::new(0.0, JACOBIAN_STEP)).ok_or_else(|| fail("the Jacobian left the image plane".into()))?;
            let jac = Matrix2::from_columns(&[(fx - f) / JACOBIAN_STEP, (fy - f) / JACOBIAN_STEP]);
            let det = jac.determinant();
            if det.is_nan() || det <= 0.0 {
                return Err(fail(format!("the distortion folds over at the normalised point ({:.6}, {:.6})", n.x, n.y)));
            }
            n -= jac.try_inverse().ok_or_else(|| fail("singular Jacobian".into()))? * r;
        }
        Err(fail(format!("no convergence to {UNDISTORT_TOLERANCE_PX} px in {MAX_ITERATIONS} iterations")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

    fn lens(distortion: Vec<f64>) -> CameraIntrinsics {
        CameraIntrinsics {
            format_version: INTRINSICS_FORMAT_VERSION,
            image_width_px: 1024,
            image_height_px: 768,
            fx_px: 1100.0,
            fy_px: 1098.0,
            cx_px: 514.2,
            cy_px: 381.9,
            distortion_model: DistortionModel::PlumbBob,
            distortion_coefficients: distortion,
            camera_from_world: Pose::IDENTITY,
        }
    }

    #[test]
    fn undistorted_points_project_back_onto_their_pixels() {
        let k = lens(vec![-0.12, 0.09, 3e-4, -2e-4, -0.02]);
        for p in [[-0.5, -0.5], [1023.5, 767.5], [514.2, 381.9], [100.0, 700.0]] {
            for start in [None, Some([0.0, 0.0])] {
                let n = k.undistort(p, start).unwrap();
                let q = k.project(&Point3::new(n[0], n[1], 1.0)).unwrap();
                assert!((q.x - p[0]).abs() < 1e-8 && (q.y - p[1]).abs() < 1e-8, "{p:?} → {q:?}");
            }
        }
        // Barrel distortion: a corner's true ray lies further out than the pinhole's.
        assert!(k.undistort([-0.5, -0.5], None).unwrap()[0] < (-0.5 - 514.2) / 1100.0);
    }

    #[test]
    fn a_folding_lens_is_refused_naming_the_pixel() {
        let e = lens(vec![-2.0, 0.0, 0.0, 0.0, 0.0]).undistort([0.0, 0.0], None).unwrap_err();
        assert_eq!((e.u_px, e.v_px), (0.0, 0.0));
        assert!(e.to_string().contains("(0.000, 0.000)"), "{e}");
    }
}
