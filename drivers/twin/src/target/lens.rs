//! Pixel corners → undistorted normalised rays: the inverse of the camera's distortion,
//! solved once per camera by Gauss–Newton on `CameraIntrinsics::project` itself, so the
//! renderer and the tracker share one forward model and cannot disagree about it.

use super::error::TargetError;
use nalgebra::{Matrix2, Point3, Vector2};
use vilcap_scene::calibration::CameraIntrinsics;

/// Largest reprojection residual a solved corner may keep, in pixels.
pub const UNDISTORT_TOLERANCE_PX: f64 = 1e-9;
const MAX_ITERATIONS: usize = 60;
/// Step of the numeric Jacobian, in normalised units (≈ 10⁻³ px at f ≈ 1000 px).
const JACOBIAN_STEP: f64 = 1e-6;

/// The undistorted normalised point `(x/z, y/z)` of every pixel corner, row-major over
/// `(width + 1) × (height + 1)` corners.
#[derive(Debug, Clone)]
pub struct LensMap {
    intrinsics: CameraIntrinsics,
    corners: Vec<[f64; 2]>,
}

impl LensMap {
    pub fn new(intrinsics: &CameraIntrinsics) -> Result<LensMap, TargetError> {
        intrinsics.validate().map_err(|f| TargetError::Intrinsics(f.to_string()))?;
        let (w, h) = (intrinsics.image_width_px as usize, intrinsics.image_height_px as usize);
        let mut corners = Vec::with_capacity((w + 1) * (h + 1));
        for j in 0..=h {
            // Seed each row from its left neighbour: distortion is smooth, so the previous
            // solution is a far better start than the pinhole's at the image's edges.
            let mut guess: Option<[f64; 2]> = None;
            for i in 0..=w {
                let pixel = [i as f64 - 0.5, j as f64 - 0.5];
                let start = guess.unwrap_or([(pixel[0] - intrinsics.cx_px) / intrinsics.fx_px, (pixel[1] - intrinsics.cy_px) / intrinsics.fy_px]);
                let solved = undistort(intrinsics, pixel, start)?;
                corners.push(solved);
                guess = Some(solved);
            }
        }
        Ok(LensMap { intrinsics: intrinsics.clone(), corners })
    }

    /// The undistorted normalised point of corner `(i, j)`: pixel coordinates
    /// `(i − ½, j − ½)`, `i ≤ width`, `j ≤ height`.
    pub fn corner(&self, i: u32, j: u32) -> [f64; 2] {
        self.corners[j as usize * (self.intrinsics.image_width_px as usize + 1) + i as usize]
    }

    pub fn intrinsics(&self) -> &CameraIntrinsics {
        &self.intrinsics
    }
}

fn project(intrinsics: &CameraIntrinsics, n: [f64; 2]) -> Option<Vector2<f64>> {
    intrinsics.project(&Point3::new(n[0], n[1], 1.0)).map(|p| p.coords)
}

/// The normalised point that `intrinsics` projects onto `pixel`, from `start`.
fn undistort(intrinsics: &CameraIntrinsics, pixel: [f64; 2], start: [f64; 2]) -> Result<[f64; 2], TargetError> {
    let fail = |reason: String| TargetError::Undistort { u_px: pixel[0], v_px: pixel[1], reason };
    let target = Vector2::new(pixel[0], pixel[1]);
    let mut n = Vector2::new(start[0], start[1]);
    for _ in 0..MAX_ITERATIONS {
        let f = project(intrinsics, [n.x, n.y]).ok_or_else(|| fail("the iterate left the image plane".into()))?;
        let r = f - target;
        if r.norm() < UNDISTORT_TOLERANCE_PX {
            return Ok([n.x, n.y]);
        }
        let fx = project(intrinsics, [n.x + JACOBIAN_STEP, n.y]).ok_or_else(|| fail("the Jacobian left the image plane".into()))?;
        let fy = project(intrinsics, [n.x, n.y + JACOBIAN_STEP]).ok_or_else(|| fail("the Jacobian left the image plane".into()))?;
        let jac = Matrix2::from_columns(&[(fx - f) / JACOBIAN_STEP, (fy - f) / JACOBIAN_STEP]);
        if jac.determinant() <= 0.0 {
            return Err(fail(format!("the distortion folds over at the normalised point ({:.6}, {:.6})", n.x, n.y)));
        }
        let step = jac.try_inverse().ok_or_else(|| fail("singular Jacobian".into()))? * r;
        n -= step;
    }
    Err(fail(format!("no convergence to {UNDISTORT_TOLERANCE_PX} px in {MAX_ITERATIONS} iterations")))
}
