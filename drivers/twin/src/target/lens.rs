//! Pixel corners → undistorted normalised rays: the inverse of the camera's distortion
//! (`CameraIntrinsics::undistort`, Gauss–Newton on its own `project`), solved once per
//! camera, so the renderer and the tracker share one forward model and cannot disagree
//! about it.

use super::error::TargetError;
use vilcap_scene::calibration::CameraIntrinsics;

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
                let solved = intrinsics
                    .undistort(pixel, guess)
                    .map_err(|e| TargetError::Undistort { u_px: e.u_px, v_px: e.v_px, reason: e.reason })?;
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
