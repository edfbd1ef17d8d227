//! `[world.projector]`: the projector's physics beyond `[projector]`'s resolution and
//! timing. Pose: `position_m` plus either `forward` (and `up`) or `rotation_xyz_deg`
//! (frame.rs); the local frame is OpenCV's (x right, y down, z along the beam).
//!
//! Response per primary, drive `v ∈ [0, 1]` with knee `k` and exponent `γ`:
//!
//! ```text
//! g(v) = v^γ                                   (v ≥ k)
//! g(v) = k^γ · (v / k)^(2γ)                   (v < k: slower than the power law)
//! ```
//!
//! Mixing `M` (rows: camera R, G, B; columns: projector primaries), black level and
//! flare as in design/image-formation.md: `L_black = black_level_fraction · M · 1`,
//! flare adds `flare_fraction` of the frame's mean light uniformly.

use super::frame::{rotation_from_forward_up, rotation_from_xyz_deg};
use super::screen::z_up;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectorPhysics {
    pub position_m: [f64; 3],
    #[serde(default)]
    pub forward: Option<[f64; 3]>,
    #[serde(default = "z_up")]
    pub up: [f64; 3],
    #[serde(default)]
    pub rotation_xyz_deg: Option<[f64; 3]>,
    /// Pinhole intrinsics: give `fx_px` and `fy_px` (and optionally `cx_px`, `cy_px`,
    /// default the image centre), or `throw_ratio_rel` (distance / image width:
    /// fx = fy = throw_ratio_rel · width_px), not both.
    #[serde(default)]
    pub fx_px: Option<f64>,
    #[serde(default)]
    pub fy_px: Option<f64>,
    #[serde(default)]
    pub cx_px: Option<f64>,
    #[serde(default)]
    pub cy_px: Option<f64>,
    #[serde(default)]
    pub throw_ratio_rel: Option<f64>,
    #[serde(default = "gamma")]
    pub response_gamma_rel: f64,
    /// Drive value below which the response falls off faster (the knee), in [0, 1).
    #[serde(default = "knee")]
    pub response_knee_fraction: f64,
    /// `M`: camera RGB per unit primary response; not singular, entries ≥ 0.
    #[serde(default = "mixing")]
    pub mixing_rel: [[f64; 3]; 3],
    /// Light of a black frame, as a fraction of full white (1/contrast).
    #[serde(default = "black")]
    pub black_level_fraction: f64,
    #[serde(default = "flare")]
    pub flare_fraction: f64,
    /// The body as a box in the projector's frame (occludes, and must not be lit).
    #[serde(default = "body_min")]
    pub body_box_min_m: [f64; 3],
    #[serde(default = "body_max")]
    pub body_box_max_m: [f64; 3],
}

fn gamma() -> f64 {
    2.2
}
fn knee() -> f64 {
    0.03
}
/// A DLP-like mixing: each primary leaks into the other channels (never diagonal).
pub(crate) fn mixing() -> [[f64; 3]; 3] {
    [[0.90, 0.10, 0.02], [0.08, 0.85, 0.07], [0.02, 0.12, 0.88]]
}
fn black() -> f64 {
    0.001
}
fn flare() -> f64 {
    0.0005
}
fn body_min() -> [f64; 3] {
    [-0.15, -0.06, -0.30]
}
fn body_max() -> [f64; 3] {
    [0.15, 0.06, 0.0]
}

/// Pinhole intrinsics in pixels (x right, y down, pixel centres at integer + 0.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
}

impl ProjectorPhysics {
    /// For a checked spec; `None` if neither form is given.
    pub fn intrinsics(&self, width_px: u32, height_px: u32) -> Option<Intrinsics> {
        let (fx, fy) = match (self.fx_px, self.fy_px, self.throw_ratio_rel) {
            (Some(fx), Some(fy), _) => (fx, fy),
            (_, _, Some(t)) => (t * width_px as f64, t * width_px as f64),
            _ => return None,
        };
        Some(Intrinsics {
            fx_px: fx,
            fy_px: fy,
            cx_px: self.cx_px.unwrap_or(width_px as f64 / 2.0),
            cy_px: self.cy_px.unwrap_or(height_px as f64 / 2.0),
        })
    }

    /// `world_from_projector`'s rotation; `None` when the given form is degenerate.
    pub fn rotation(&self) -> Option<Rotation3<f64>> {
        match (self.forward, self.rotation_xyz_deg) {
            (Some(f), None) => rotation_from_forward_up(f, self.up),
            (None, Some(r)) => Some(rotation_from_xyz_deg(r)),
            _ => None,
        }
    }

    pub fn world_from_projector(&self) -> Option<Isometry3<f64>> {
        let r = self.rotation()?;
        let [x, y, z] = self.position_m;
        Some(Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_rotation_matrix(&r)))
    }

    /// `g(v)` of the module doc, for v clamped to [0, 1].
    pub fn response(&self, v: f64) -> f64 {
        let (k, g) = (self.response_knee_fraction, self.response_gamma_rel);
        let v = v.clamp(0.0, 1.0);
        if v >= k || k <= 0.0 {
            v.powf(g)
        } else {
            k.powf(g) * (v / k).powf(2.0 * g)
        }
    }
}
