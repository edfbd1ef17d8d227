//! Sampling GGX's distribution of visible normals (Heitz 2018, "Sampling the GGX
//! distribution of visible normals"), used only by the deterministic quadratures
//! (spec_table.rs, albedo.rs). In the shading frame: n = +z. With (u1, u2) on a
//! midpoint grid the sampled directions are a quadrature rule whose weights are
//! exactly the pdf below, so the specular integrand becomes G2/G1 — smooth and bounded.

use std::f64::consts::PI;

use super::ggx::{ggx_d, smith_g1};
use super::vec3::{cross, normalize};

/// The microfacet normal h for (u1, u2) ∈ [0,1)², outgoing direction `wo` (z > 0).
pub fn sample_visible_normal(alpha: f64, wo: [f64; 3], u1: f64, u2: f64) -> [f64; 3] {
    // Stretch to the hemisphere configuration (α = 1).
    let vh = normalize([alpha * wo[0], alpha * wo[1], wo[2]]).unwrap_or([0.0, 0.0, 1.0]);
    let lensq = vh[0] * vh[0] + vh[1] * vh[1];
    let t1 = if lensq > 0.0 {
        let inv = 1.0 / lensq.sqrt();
        [-vh[1] * inv, vh[0] * inv, 0.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let t2 = cross(vh, t1);
    // A point on the disc, its lower half squeezed by the projected hemisphere.
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let p1 = r * phi.cos();
    let mut p2 = r * phi.sin();
    let s = 0.5 * (1.0 + vh[2]);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    let p3 = (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    let nh = [0, 1, 2].map(|i| p1 * t1[i] + p2 * t2[i] + p3 * vh[i]);
    // Unstretch.
    normalize([alpha * nh[0], alpha * nh[1], nh[2].max(0.0)]).unwrap_or([0.0, 0.0, 1.0])
}

/// The nodes and weights of the radial coordinate u1 for an n-point rule: midpoints in
/// t with u1 = 1 − (1 − t)⁴, weight 4(1 − t)³ / n. GGX's visible normals have a long
/// tail (a fraction ≈ α² of them lies at u1 > 1 − α², the grazing microfacets that
/// reflect below the horizon); a uniform grid in u1 never reaches it for small α, this
/// one puts ≈ n α^½ nodes there.
pub fn radial_nodes(n: usize) -> impl Iterator<Item = (f64, f64)> {
    (0..n).map(move |i| {
        let t = (i as f64 + 0.5) / n as f64;
        let r = 1.0 - t;
        (1.0 - r * r * r * r, 4.0 * r * r * r / n as f64)
    })
}

/// The density over ωi of reflecting `wo` about a sampled visible normal h:
/// `G1(ωo) D(h) / (4 μo)` (the 1/(4 ωo·h) Jacobian cancels the ωo·h of D_ωo).
pub fn reflected_pdf(alpha: f64, cos_no: f64, cos_nh: f64) -> f64 {
    if cos_no.is_nan() || cos_no <= 0.0 {
        return 0.0;
    }
    smith_g1(alpha, cos_no) * ggx_d(alpha, cos_nh) / (4.0 * cos_no)
}
