//! The microfacet pieces of the specular lobe, each a plain function of cosines.
//!
//! - Roughness: `alpha` is the GGX width α itself (not perceptual roughness; for a
//!   perceptual roughness r, α = r², see [`alpha_from_perceptual_roughness`]).
//! - Normal distribution (Trowbridge–Reitz / GGX), with μ_h = n·h:
//!   `D(h) = α² / (π (μ_h² (α² − 1) + 1)²)` for μ_h > 0, else 0.
//!   Normalised so that ∫ D(h) (n·h) dω_h = 1.
//! - Smith Λ for GGX, exact, μ = n·ω: `Λ(ω) = (−1 + √(1 + α² tan²θ)) / 2`,
//!   tan²θ = (1 − μ²)/μ²; `G1(ω) = 1 / (1 + Λ(ω))`.
//! - Masking–shadowing: **height-correlated** Smith,
//!   `G2(ωi, ωo) = 1 / (1 + Λ(ωi) + Λ(ωo))` when both are above the surface and on
//!   the front of the microfacet (ω·h > 0), else 0. It is ≥ G1(ωi) G1(ωo) (the
//!   separable form) and equals 1 at normal incidence and exitance.
//! - Fresnel (Schlick), c = ω·h clamped to [0, 1]: `F = F0 + (1 − F0)(1 − c)⁵`, per
//!   channel. F(1) = F0, F(0) = 1.

use std::f64::consts::PI;

/// α = r² for a perceptual ("linear") roughness r.
pub fn alpha_from_perceptual_roughness(roughness: f64) -> f64 {
    roughness * roughness
}

/// GGX D(h) for μ_h = n·h.
pub fn ggx_d(alpha: f64, cos_nh: f64) -> f64 {
    if cos_nh.is_nan() || cos_nh <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = cos_nh * cos_nh * (a2 - 1.0) + 1.0;
    a2 / (PI * t * t)
}

/// Smith Λ for GGX at μ = n·ω; +∞ at or below the horizon (fully masked).
pub fn ggx_lambda(alpha: f64, cos_n: f64) -> f64 {
    if cos_n.is_nan() || cos_n <= 0.0 {
        return f64::INFINITY;
    }
    let mu2 = cos_n * cos_n;
    let tan2 = (1.0 - mu2).max(0.0) / mu2;
    ((1.0 + alpha * alpha * tan2).sqrt() - 1.0) / 2.0
}

/// Smith G1 = 1 / (1 + Λ).
pub fn smith_g1(alpha: f64, cos_n: f64) -> f64 {
    1.0 / (1.0 + ggx_lambda(alpha, cos_n))
}

/// Height-correlated Smith G2 for directions with μi = n·ωi, μo = n·ωo (the caller
/// has already checked ω·h > 0 for both; see brdf.rs).
pub fn smith_g2(alpha: f64, cos_ni: f64, cos_no: f64) -> f64 {
    1.0 / (1.0 + ggx_lambda(alpha, cos_ni) + ggx_lambda(alpha, cos_no))
}

/// The Schlick weight (1 − c)⁵ with c clamped to [0, 1]: F = F0 (1 − w) + w.
pub fn schlick_weight(cos_vh: f64) -> f64 {
    let m = (1.0 - cos_vh.clamp(0.0, 1.0)).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

/// Schlick Fresnel for one channel.
pub fn schlick_fresnel(f0: f64, cos_vh: f64) -> f64 {
    let w = schlick_weight(cos_vh);
    f0 * (1.0 - w) + w
}

pub fn schlick_fresnel_rgb(f0: [f64; 3], cos_vh: f64) -> [f64; 3] {
    f0.map(|f| schlick_fresnel(f, cos_vh))
}
