//! `[world.cameras.<name>]`: a camera's optics. Where it stands and looks is in
//! `[[cameras]]` (`position_m`, `forward`); `up` here fixes its roll (OpenCV frame:
//! x right, y down, z forward; frame.rs).
//!
//! Distortion is OpenCV's (Brown–Conrady) on normalised coordinates (x, y), r² = x² + y²:
//!
//! ```text
//! x' = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²)
//! y' = y (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y²) + 2 p2 x y
//! ```
//!
//! Vignetting: `V(u) = 1 − vignetting_corner_fraction · (ρ/ρ_corner)²`, ρ the distance
//! from the principal point; so V = 1 − fraction at the farthest corner.

use super::screen::z_up;
use super::projector::Intrinsics;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraOptics {
    /// Focal length in pixels (fx = fy: square pixels).
    pub focal_px: f64,
    /// Default: the sensor's centre.
    #[serde(default)]
    pub principal_point_px: Option<[f64; 2]>,
    #[serde(default)]
    pub k1_rel: f64,
    #[serde(default)]
    pub k2_rel: f64,
    #[serde(default)]
    pub p1_rel: f64,
    #[serde(default)]
    pub p2_rel: f64,
    #[serde(default)]
    pub k3_rel: f64,
    /// Light lost at the farthest corner, in [0, 1).
    #[serde(default = "vignetting")]
    pub vignetting_corner_fraction: f64,
    /// Gaussian optical PSF, 1-σ.
    #[serde(default = "psf")]
    pub psf_sigma_px: f64,
    /// Rolling shutter: start of row r is r × this after row 0; 0 is a global shutter.
    #[serde(default)]
    pub rolling_shutter_line_secs: f64,
    #[serde(default = "z_up")]
    pub up: [f64; 3],
    #[serde(default = "body_min")]
    pub body_box_min_m: [f64; 3],
    #[serde(default = "body_max")]
    pub body_box_max_m: [f64; 3],
}

fn vignetting() -> f64 {
    0.2
}
fn psf() -> f64 {
    0.5
}
fn body_min() -> [f64; 3] {
    [-0.03, -0.03, -0.08]
}
fn body_max() -> [f64; 3] {
    [0.03, 0.03, 0.0]
}

impl CameraOptics {
    pub fn intrinsics(&self, width_px: u32, height_px: u32) -> Intrinsics {
        let [cx, cy] = self.principal_point_px.unwrap_or([width_px as f64 / 2.0, height_px as f64 / 2.0]);
        Intrinsics { fx_px: self.focal_px, fy_px: self.focal_px, cx_px: cx, cy_px: cy }
    }

    /// `[k1, k2, p1, p2, k3]`, OpenCV's order.
    pub fn distortion(&self) -> [f64; 5] {
        [self.k1_rel, self.k2_rel, self.p1_rel, self.p2_rel, self.k3_rel]
    }
}
