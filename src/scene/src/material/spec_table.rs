//! The directional albedo of the specular lobe alone, tabulated once per process.
//!
//! For a direction at μ = n·ω and roughness α, with Schlick's F = F0 (1 − w) + w:
//!
//! ```text
//! E_spec(μ; α, F0) = ∫ D G2 F / (4 μi μo) · μi dωi = F0 · A(μ, α) + B(μ, α)
//! A = ∫ D G2 (1 − w(ωo·h)) / (4 μo) dωi,   B = ∫ D G2 w(ωo·h) / (4 μo) dωi
//! ```
//!
//! Linear in F0, so one table of A and B serves every F0 (and every channel).
//!
//! Grid: s = √μ uniform on [0, 1] (`MU_NODES` nodes; dense near grazing, where E
//! changes fastest) × ln α uniform on [ln `ALPHA_MIN`, ln `ALPHA_MAX`] (`ALPHA_NODES`
//! nodes). Each node: a `QUAD`×`QUAD` midpoint rule over GGX visible-normal samples
//! (vndf.rs; radial nodes graded toward the grazing tail), on which the integrand is G2/G1(ωo) times w or 1 − w. The μ = 0 node is
//! evaluated at μ = 1e-6 (its limit). Lookup is Catmull–Rom in s, then in ln α (linear
//! ghost nodes past the ends), so every value is a fixed linear combination of nodes.
//!
//! The cosine-weighted hemispherical average `E_avg = 2 ∫₀¹ E(μ) μ dμ` is the exact
//! integral of that interpolant (Gauss–Legendre, exact per segment), so the coupled diffuse term
//! of brdf.rs integrates to exactly what it claims. The table's own error against the
//! exact integrals is tested (spec_table_matches_fine_quadrature) to stay below 4e-4
//! (measured 2.9e-4 against a 192-point rule; the 64-point rule errs low).

use std::sync::OnceLock;

use super::ggx::{ggx_lambda, schlick_weight};
use super::vec3::dot;
use super::vndf::{radial_nodes, sample_visible_normal};

pub const ALPHA_MIN: f64 = 0.01;
pub const ALPHA_MAX: f64 = 1.0;
const MU_NODES: usize = 65;
const ALPHA_NODES: usize = 49;
const QUAD: usize = 64;

/// A and B (see above) at one (μ, α), by an n×n midpoint rule over visible normals.
/// Also the reference for the table's own test, at higher n.
pub fn specular_albedo_parts(alpha: f64, cos_no: f64, n: usize) -> (f64, f64) {
    let mu_o = cos_no.clamp(1e-6, 1.0);
    let wo = [(1.0 - mu_o * mu_o).sqrt(), 0.0, mu_o];
    let lambda_o = ggx_lambda(alpha, mu_o);
    let (mut a, mut b) = (0.0, 0.0);
    for (u1, weight) in radial_nodes(n) {
        for j in 0..n {
            let u2 = (j as f64 + 0.5) / n as f64;
            let h = sample_visible_normal(alpha, wo, u1, u2);
            let c = dot(wo, h);
            let wi = [0, 1, 2].map(|k| 2.0 * c * h[k] - wo[k]);
            if wi[2].is_nan() || wi[2] <= 0.0 || c.is_nan() || c <= 0.0 {
                continue;
            }
            // G2 / G1(ωo), written so that neither tiny factor is formed at grazing.
            let ratio = (1.0 + lambda_o) / (1.0 + lambda_o + ggx_lambda(alpha, wi[2]));
            let w = schlick_weight(c);
            a += weight * ratio * (1.0 - w);
            b += weight * ratio * w;
        }
    }
    (a / n as f64, b / n as f64)
}

pub struct SpecTable {
    /// [alpha node][mu node] → (A, B).
    parts: Vec<[(f64, f64); MU_NODES]>,
    /// [alpha node] → (A_avg, B_avg): the exact average of that row's interpolant.
    averages: Vec<(f64, f64)>,
}

/// Catmull–Rom weights of nodes k−1, k, k+1, k+2 at fraction t of [k, k+1].
fn catmull_rom(t: f64) -> [f64; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        (-t3 + 2.0 * t2 - t) / 2.0,
        (3.0 * t3 - 5.0 * t2 + 2.0) / 2.0,
        (-3.0 * t3 + 4.0 * t2 + t) / 2.0,
        (t3 - t2) / 2.0,
    ]
}

/// The segment and fraction of x ∈ [0, nodes − 1].
fn segment(x: f64, nodes: usize) -> (usize, f64) {
    let k = (x.max(0.0).floor() as usize).min(nodes - 2);
    (k, (x - k as f64).clamp(0.0, 1.0))
}

fn alpha_coordinate(alpha: f64) -> (usize, f64) {
    let a = alpha.clamp(ALPHA_MIN, ALPHA_MAX);
    segment((a / ALPHA_MIN).ln() / (ALPHA_MAX / ALPHA_MIN).ln() * (ALPHA_NODES - 1) as f64, ALPHA_NODES)
}

fn mu_coordinate(cos_n: f64) -> (usize, f64) {
    segment(cos_n.clamp(0.0, 1.0).sqrt() * (MU_NODES - 1) as f64, MU_NODES)
}

fn alpha_node(k: usize) -> f64 {
    ALPHA_MIN * (ALPHA_MAX / ALPHA_MIN).powf(k as f64 / (ALPHA_NODES - 1) as f64)
}

/// Node k of a row, with linear ghost nodes past either end (so the interpolant is
/// still a fixed linear combination of node values).
fn at<T: Copy>(row: &[T], k: isize, lin: impl Fn(T, T) -> T) -> T {
    let n = row.len() as isize;
    if k < 0 {
        lin(row[0], row[1])
    } else if k >= n {
        lin(row[(n - 1) as usize], row[(n - 2) as usize])
    } else {
        row[k as usize]
    }
}

fn ghost(p: (f64, f64), q: (f64, f64)) -> (f64, f64) {
    (2.0 * p.0 - q.0, 2.0 * p.1 - q.1)
}

/// Catmull–Rom interpolation along one row at segment (k, t).
fn interpolate(row: &[(f64, f64)], k: usize, t: f64) -> (f64, f64) {
    let w = catmull_rom(t);
    let mut out = (0.0, 0.0);
    for (i, wi) in w.iter().enumerate() {
        let p = at(row, k as isize - 1 + i as isize, ghost);
        out.0 += wi * p.0;
        out.1 += wi * p.1;
    }
    out
}

/// 2 ∫₀¹ E μ dμ = 4 ∫₀¹ E(s) s³ ds for the row's interpolant, exactly: per segment the
/// integrand is a polynomial of degree 6, which 4-point Gauss–Legendre integrates exactly.
fn cosine_average(row: &[(f64, f64); MU_NODES]) -> (f64, f64) {
    const X: [f64; 4] = [-0.861_136_311_594_052_6, -0.339_981_043_584_856_3, 0.339_981_043_584_856_3, 0.861_136_311_594_052_6];
    const W: [f64; 4] = [0.347_854_845_137_453_9, 0.652_145_154_862_546_1, 0.652_145_154_862_546_1, 0.347_854_845_137_453_9];
    let step = 1.0 / (MU_NODES - 1) as f64;
    let mut total = (0.0, 0.0);
    for k in 0..MU_NODES - 1 {
        for (x, w) in X.iter().zip(W) {
            let t = 0.5 * (x + 1.0);
            let s = (k as f64 + t) * step;
            let e = interpolate(row, k, t);
            let weight = 4.0 * s * s * s * w * 0.5 * step;
            total.0 += weight * e.0;
            total.1 += weight * e.1;
        }
    }
    total
}

impl SpecTable {
    fn build() -> SpecTable {
        let mut parts = Vec::with_capacity(ALPHA_NODES);
        let mut averages = Vec::with_capacity(ALPHA_NODES);
        for ka in 0..ALPHA_NODES {
            let alpha = alpha_node(ka);
            let mut row = [(0.0, 0.0); MU_NODES];
            for (km, entry) in row.iter_mut().enumerate() {
                let s = km as f64 / (MU_NODES - 1) as f64;
                *entry = specular_albedo_parts(alpha, s * s, QUAD);
            }
            averages.push(cosine_average(&row));
            parts.push(row);
        }
        SpecTable { parts, averages }
    }

    /// The table, built on first use (a fraction of a second).
    pub fn get() -> &'static SpecTable {
        static TABLE: OnceLock<SpecTable> = OnceLock::new();
        TABLE.get_or_init(SpecTable::build)
    }

    /// (A, B) at (μ, α): Catmull–Rom in √μ, then in ln α.
    pub fn parts(&self, alpha: f64, cos_n: f64) -> (f64, f64) {
        let (ka, ta) = alpha_coordinate(alpha);
        let (km, tm) = mu_coordinate(cos_n);
        // Only the four α rows the cubic touches (ghost rows from the end rows).
        let row_at = |k: usize| interpolate(&self.parts[k], km, tm);
        let last = ALPHA_NODES - 1;
        let w = catmull_rom(ta);
        let mut out = (0.0, 0.0);
        for (i, wi) in w.iter().enumerate() {
            let k = ka as isize - 1 + i as isize;
            let p = if k < 0 {
                ghost(row_at(0), row_at(1))
            } else if k as usize > last {
                ghost(row_at(last), row_at(last - 1))
            } else {
                row_at(k as usize)
            };
            out.0 += wi * p.0;
            out.1 += wi * p.1;
        }
        out
    }

    /// (A_avg, B_avg) at α: the same interpolation in ln α of the rows' exact averages,
    /// hence the exact average of the interpolant at α.
    pub fn averages(&self, alpha: f64) -> (f64, f64) {
        let (ka, ta) = alpha_coordinate(alpha);
        interpolate(&self.averages, ka, ta)
    }

    /// E_spec per channel at (μ, α) for Schlick F0 per channel.
    pub fn albedo(&self, alpha: f64, f0: [f64; 3], cos_n: f64) -> [f64; 3] {
        let (a, b) = self.parts(alpha, cos_n);
        f0.map(|f| (f * a + b).clamp(0.0, 1.0))
    }

    pub fn average_albedo(&self, alpha: f64, f0: [f64; 3]) -> [f64; 3] {
        let (a, b) = self.averages(alpha);
        f0.map(|f| (f * a + b).clamp(0.0, 1.0))
    }
}
