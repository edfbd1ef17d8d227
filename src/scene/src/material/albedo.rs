//! Directional albedo A(ωo) = ∫ f(ωi, ωo) μi dωi of a [`Material`], by a deterministic
//! quadrature that calls the material's own `eval_diffuse` and `eval_specular` (so it
//! checks the BRDF a renderer sees, not the formulas it was built from). The two terms
//! have very different shapes, so each gets the rule that suits it:
//!
//! - diffuse: a product midpoint rule over s = √μi ∈ (0, 1) and φ ∈ (0, 2π):
//!   ∫ f_d μi dωi = ∫∫ f_d · 2 s³ ds dφ — graded toward grazing, where the coupling's
//!   (1 − E(μi)) changes fastest;
//! - specular: GGX visible-normal reflections of ωo on an m×m grid (vndf.rs, radial
//!   nodes graded toward the tail): ∫ f_s μi dωi = ∫∫ f_s μi / p(ωi) du1 du2.
//!
//! m = ⌈√(samples/2)⌉ for each. The error estimate is |A_m − A_⌈m/2⌉|, the coarse
//! rule's deviation, which bounds the fine rule's error for a rule that converges (by
//! about the convergence factor, 2–4×, it is conservative).

use std::f64::consts::PI;

use super::brdf::Material;
use super::vec3::dot;
use super::vndf::{radial_nodes, reflected_pdf, sample_visible_normal};

const N: [f64; 3] = [0.0, 0.0, 1.0];

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlbedoEstimate {
    pub albedo: [f64; 3],
    /// Estimated absolute quadrature error per channel.
    pub error: [f64; 3],
    /// Directions evaluated for `albedo` (the coarse check's are not counted).
    pub samples: usize,
}

/// A(ωo) with ωo in the shading frame (n = +z; normalised here). `samples` (at least
/// 8) is the budget of the fine rule. Zero for ωo at or below the horizon.
pub fn directional_albedo(material: &Material, wo: [f64; 3], samples: usize) -> AlbedoEstimate {
    let none = AlbedoEstimate { albedo: [0.0; 3], error: [0.0; 3], samples: 0 };
    let Some(wo) = super::vec3::normalize(wo) else { return none };
    if wo[2].is_nan() || wo[2] <= 0.0 {
        return none;
    }
    let m = ((samples.max(8) as f64 / 2.0).sqrt().ceil()) as usize;
    let rule = |m: usize| {
        let d = diffuse_rule(material, wo, m);
        let s = specular_rule(material, wo, m);
        [0, 1, 2].map(|c| d[c] + s[c])
    };
    let fine = rule(m);
    let coarse = rule(m.div_ceil(2));
    AlbedoEstimate {
        albedo: fine,
        error: [0, 1, 2].map(|c| (fine[c] - coarse[c]).abs()),
        samples: 2 * m * m,
    }
}

fn diffuse_rule(material: &Material, wo: [f64; 3], m: usize) -> [f64; 3] {
    let mut total = [0.0; 3];
    let weight = 2.0 * PI / (m * m) as f64;
    for i in 0..m {
        let s = (i as f64 + 0.5) / m as f64;
        let mu = s * s;
        let sin_t = (1.0 - mu * mu).max(0.0).sqrt();
        for j in 0..m {
            let phi = 2.0 * PI * (j as f64 + 0.5) / m as f64;
            let wi = [sin_t * phi.cos(), sin_t * phi.sin(), mu];
            let f = material.eval_diffuse(N, wi, wo);
            for c in 0..3 {
                // μi dωi = μ dμ dφ = 2 s³ ds dφ
                total[c] += f[c] * 2.0 * s * s * s * weight;
            }
        }
    }
    total
}

fn specular_rule(material: &Material, wo: [f64; 3], m: usize) -> [f64; 3] {
    let alpha = material.alpha();
    let mut total = [0.0; 3];
    for (u1, weight) in radial_nodes(m) {
        for j in 0..m {
            let u2 = (j as f64 + 0.5) / m as f64;
            let h = sample_visible_normal(alpha, wo, u1, u2);
            let c = dot(wo, h);
            let wi = [0, 1, 2].map(|k| 2.0 * c * h[k] - wo[k]);
            let pdf = reflected_pdf(alpha, wo[2], h[2]);
            if !(wi[2] > 0.0 && pdf > 0.0) {
                continue;
            }
            let f = material.eval_specular(N, wi, wo);
            for ch in 0..3 {
                total[ch] += f[ch] * wi[2] / pdf * weight / m as f64;
            }
        }
    }
    total
}
