//! Spatially varying materials: a map from surface UV to a [`Material`], for the
//! twin's "spatially varying" object.
//!
//! [`SmoothTextureMaterial`], with integer cycle counts k_u, k_v (so the texture is
//! seamless across the UV square's edges) and (u, v) ∈ ℝ² (periodic with period 1):
//!
//! ```text
//! t_ρ(u, v) = ½ (1 + sin(2π k_u u) · sin(2π k_v v))
//! t_α(u, v) = ½ (1 + cos(2π k_u u) · cos(2π k_v v))
//! ρ(u, v)   = (1 − t_ρ) ρ_a + t_ρ ρ_b                  (per channel)
//! α(u, v)   = exp((1 − t_α) ln α_a + t_α ln α_b)       (geometric: roughness is
//!                                                       perceived multiplicatively)
//! F0(u, v)  = F0 (constant: a dielectric's F0 does not vary across one object)
//! ```
//!
//! Every value is a convex (or geometric) combination of checked end points, so every
//! UV gives a valid material; non-finite UVs read as (0, 0).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::brdf::Material;
use super::error::{MaterialError, MaterialResult};
use super::spec_table::{ALPHA_MAX, ALPHA_MIN};

pub trait SpatialMaterial {
    fn material_at(&self, uv: [f64; 2]) -> Material;
}

/// A uniform material is a spatial material that ignores UV.
impl SpatialMaterial for Material {
    fn material_at(&self, _uv: [f64; 2]) -> Material {
        *self
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothTextureMaterial {
    pub albedo_a: [f64; 3],
    pub albedo_b: [f64; 3],
    pub alpha_a: f64,
    pub alpha_b: f64,
    pub f0: [f64; 3],
    pub cycles_u: u32,
    pub cycles_v: u32,
}

impl SmoothTextureMaterial {
    /// Checks the end points (each must make a valid [`Material`]).
    pub fn check(&self) -> MaterialResult<()> {
        Material::new(self.albedo_a, self.f0, self.alpha_a)?;
        Material::new(self.albedo_b, self.f0, self.alpha_b)?;
        if self.cycles_u == 0 && self.cycles_v == 0 {
            return Err(MaterialError::InvalidParameter {
                name: "cycles_u, cycles_v",
                value: "0, 0".into(),
                reason: "a texture with no cycles is a uniform material; use Material".into(),
            });
        }
        Ok(())
    }

    /// (t_ρ, t_α) at a UV (see the module doc).
    pub fn weights(&self, uv: [f64; 2]) -> (f64, f64) {
        let (u, v) = if uv.iter().all(|x| x.is_finite()) { (uv[0], uv[1]) } else { (0.0, 0.0) };
        let (su, cu) = (2.0 * PI * self.cycles_u as f64 * u).sin_cos();
        let (sv, cv) = (2.0 * PI * self.cycles_v as f64 * v).sin_cos();
        (0.5 * (1.0 + su * sv), 0.5 * (1.0 + cu * cv))
    }
}

impl SpatialMaterial for SmoothTextureMaterial {
    fn material_at(&self, uv: [f64; 2]) -> Material {
        let (t_rho, t_alpha) = self.weights(uv);
        let albedo = [0, 1, 2].map(|c| {
            ((1.0 - t_rho) * self.albedo_a[c] + t_rho * self.albedo_b[c]).clamp(0.0, 1.0)
        });
        let alpha = ((1.0 - t_alpha) * self.alpha_a.ln() + t_alpha * self.alpha_b.ln())
            .exp()
            .clamp(ALPHA_MIN, ALPHA_MAX);
        // In range by construction for checked end points; an unchecked texture with a
        // bad end point falls back to its albedo_a/alpha_a clamped, never a panic.
        Material::new(albedo, self.f0, alpha).unwrap_or_else(|_| {
            let safe = |x: f64| if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
            Material::new(self.albedo_a.map(safe), self.f0.map(safe), alpha)
                .or_else(|_| Material::new([0.0; 3], [0.0; 3], ALPHA_MAX))
                .expect("constant material is valid")
        })
    }
}
