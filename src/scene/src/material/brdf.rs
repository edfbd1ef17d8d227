//! The object's BRDF, written down exactly so that an independent renderer can rebuild
//! it. Per channel c, with unit n, ωi, ωo, μi = n·ωi, μo = n·ωo, h = (ωi + ωo)/|ωi + ωo|,
//! and the cosine of the rendering integral NOT included:
//!
//! ```text
//! f = f_d + f_s,   both 0 unless μi > 0 and μo > 0 (reflection only)
//! f_s = D(h) · G2(ωi, ωo) · F_c(ωo·h) / (4 μi μo)        (0 unless ωi·h, ωo·h > 0)
//! f_d = (ρ_c / π) · (1 − E_c(μi)) · (1 − E_c(μo)) / (1 − Ē_c)
//! ```
//!
//! D, G2 (height-correlated Smith) and F (Schlick, F0_c) as in ggx.rs; α is the GGX
//! width itself, α ∈ [0.01, 1]. `E_c(μ) = E_spec(μ; α, F0_c)` is the directional albedo of
//! f_s alone, `Ē_c = 2∫₀¹ E_c(μ) μ dμ` its cosine-weighted average (spec_table.rs: the
//! exact integrals, tabulated; f_d is set to 0 where 1 − Ē_c < 1e-12).
//!
//! Why this coupling (Kelemen & Szirmay-Kalos 2001; Kulla & Conty 2017): it is symmetric
//! in ωi and ωo, so f is reciprocal, and the diffuse term's directional albedo is
//! exactly ρ_c (1 − E_c(μo)), hence
//!
//! ```text
//! ∫ f μi dωi = E_c(μo) + ρ_c (1 − E_c(μo)) ≤ 1   for ρ_c ≤ 1,
//! ```
//!
//! with equality for ρ_c = 1 (a white material passes the furnace test at every angle).
//! The only slack is the table's error against the exact E_spec (< 4e-4, tested). A
//! Schlick F0 = 0 does not switch the lobe off ((1 − c)⁵ remains at grazing); the
//! coupling makes the diffuse term give up exactly that energy.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::error::{check_unit_rgb, MaterialError, MaterialResult};
use super::ggx::{ggx_d, schlick_fresnel_rgb, smith_g2};
use super::spec_table::{SpecTable, ALPHA_MAX, ALPHA_MIN};
use super::vec3::{add, dot, normalize};

/// The three numbers a material is (what files hold).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Diffuse albedo ρ per channel, in [0, 1].
    pub albedo: [f64; 3],
    /// Schlick F0 per channel, in [0, 1].
    pub f0: [f64; 3],
    /// GGX α (not perceptual roughness), in [0.01, 1].
    pub alpha: f64,
}

/// A checked material with its lobe's average albedo cached (brdf.rs's Ē).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MaterialSpec", into = "MaterialSpec")]
pub struct Material {
    albedo: [f64; 3],
    f0: [f64; 3],
    alpha: f64,
    /// 1 / (1 − Ē_c), or 0 where 1 − Ē_c < 1e-12.
    inv_one_minus_avg: [f64; 3],
}

impl TryFrom<MaterialSpec> for Material {
    type Error = MaterialError;
    fn try_from(s: MaterialSpec) -> MaterialResult<Material> {
        Material::new(s.albedo, s.f0, s.alpha)
    }
}

impl From<Material> for MaterialSpec {
    fn from(m: Material) -> MaterialSpec {
        MaterialSpec { albedo: m.albedo, f0: m.f0, alpha: m.alpha }
    }
}

impl Material {
    pub fn new(albedo: [f64; 3], f0: [f64; 3], alpha: f64) -> MaterialResult<Material> {
        check_unit_rgb("albedo", albedo)?;
        check_unit_rgb("f0", f0)?;
        if !(alpha.is_finite() && (ALPHA_MIN..=ALPHA_MAX).contains(&alpha)) {
            return Err(MaterialError::InvalidParameter {
                name: "alpha",
                value: alpha.to_string(),
                reason: format!(
                    "GGX alpha must be in [{ALPHA_MIN}, {ALPHA_MAX}] (the range the lobe's albedo is tabulated over)"
                ),
            });
        }
        let avg = SpecTable::get().average_albedo(alpha, f0);
        let inv_one_minus_avg = avg.map(|e| if 1.0 - e < 1e-12 { 0.0 } else { 1.0 / (1.0 - e) });
        Ok(Material { albedo, f0, alpha, inv_one_minus_avg })
    }

    pub fn albedo(&self) -> [f64; 3] {
        self.albedo
    }
    pub fn f0(&self) -> [f64; 3] {
        self.f0
    }
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    pub fn spec(&self) -> MaterialSpec {
        MaterialSpec::from(*self)
    }

    /// E_c(μ): the tabulated directional albedo of the specular lobe.
    pub fn specular_albedo(&self, cos_n: f64) -> [f64; 3] {
        SpecTable::get().albedo(self.alpha, self.f0, cos_n)
    }

    /// f(ωi, ωo) per channel (cosine not included). Zero for directions below the
    /// surface, opposite directions (no half vector) and non-finite input.
    pub fn eval(&self, n: [f64; 3], wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
        let d = self.eval_diffuse(n, wi, wo);
        let s = self.eval_specular(n, wi, wo);
        [d[0] + s[0], d[1] + s[1], d[2] + s[2]]
    }

    /// The coupled diffuse term f_d alone.
    pub fn eval_diffuse(&self, n: [f64; 3], wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
        let (mu_i, mu_o) = (dot(n, wi), dot(n, wo));
        if !(mu_i > 0.0 && mu_o > 0.0) {
            return [0.0; 3];
        }
        let table = SpecTable::get();
        let e_i = table.albedo(self.alpha, self.f0, mu_i);
        let e_o = table.albedo(self.alpha, self.f0, mu_o);
        [0, 1, 2].map(|c| {
            self.albedo[c] / PI * (1.0 - e_i[c]) * (1.0 - e_o[c]) * self.inv_one_minus_avg[c]
        })
    }

    /// The specular term f_s alone.
    pub fn eval_specular(&self, n: [f64; 3], wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
        let (mu_i, mu_o) = (dot(n, wi), dot(n, wo));
        if !(mu_i > 0.0 && mu_o > 0.0) {
            return [0.0; 3];
        }
        let Some(h) = normalize(add(wi, wo)) else {
            return [0.0; 3];
        };
        let (c_i, c_o) = (dot(wi, h), dot(wo, h));
        if !(c_i > 0.0 && c_o > 0.0) {
            return [0.0; 3];
        }
        let common = ggx_d(self.alpha, dot(n, h)) * smith_g2(self.alpha, mu_i, mu_o) / (4.0 * mu_i * mu_o);
        // ωi·h = ωo·h in exact arithmetic; their mean keeps f bit-symmetric in ωi, ωo.
        schlick_fresnel_rgb(self.f0, 0.5 * (c_i + c_o)).map(|f| f * common)
    }
}
