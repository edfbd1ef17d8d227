//! The BRDF with everything that depends only on the pixel taken out of the light loop.
//!
//! For the project's material (scene/material/brdf.rs, the formula is there) at one
//! surface point, n, ωo, μo, α, F0 and ρ are fixed for every light cell, so per pixel:
//!
//! ```text
//! k_c  = ρ_c/π · (1 − E_c(μo)) / (1 − Ē_c)          (0 where 1 − Ē_c < 1e-12)
//! Λo   = Λ(μo)
//! row  = (A, B)(s_k; α) at s_k = k/64, k = 0..64      (SpecTable::parts, exact values)
//! ```
//!
//! and per cell only `E_c(μi) = clamp(F0_c A + B, 0, 1)` by Catmull–Rom in s = √μi on
//! that row (linear ghost nodes past the ends), the half vector, D, Λ(μi) and Schlick.
//! The scene's table interpolates Catmull–Rom in s and then in ln α, both linear in the
//! node values, so the row of one α sampled at the scene's own s nodes reproduces the
//! scene's E(μ; α) to rounding (tested against `Material::eval`). The row is cached per
//! (α) by the worker, so a uniform material builds it once per thread.

use std::f64::consts::PI;

use vilcap_scene::material::spec_table::SpecTable;
use vilcap_scene::material::{ggx_d, ggx_lambda, Material};

use super::options::PointBrdf;
use crate::geometry::vec3::dot;

/// Nodes of the per-α row, s = √μ uniform on [0, 1] (the scene table's μ nodes).
const ROW_NODES: usize = 65;

/// A worker's cache of the last α row.
#[derive(Default)]
pub(crate) struct RowCache {
    alpha: Option<f64>,
    row: Vec<(f64, f64)>,
}

impl RowCache {
    fn row(&mut self, alpha: f64) -> &[(f64, f64)] {
        if self.alpha != Some(alpha) || self.row.len() != ROW_NODES {
            let table = SpecTable::get();
            self.row = (0..ROW_NODES)
                .map(|k| {
                    let s = k as f64 / (ROW_NODES - 1) as f64;
                    table.parts(alpha, s * s)
                })
                .collect();
            self.alpha = Some(alpha);
        }
        &self.row
    }
}

/// f(ωi, ωo) for one pixel, cosine not included.
pub(crate) enum PixelBrdf<'a> {
    /// ρ/π for n·ωi > 0.
    Lambertian([f64; 3]),
    Material(MaterialAtPixel<'a>),
}

pub(crate) struct MaterialAtPixel<'a> {
    n: [f64; 3],
    wo: [f64; 3],
    mu_o: f64,
    lambda_o: f64,
    alpha: f64,
    f0: [f64; 3],
    k_diffuse: [f64; 3],
    row: &'a [(f64, f64)],
}

impl<'a> PixelBrdf<'a> {
    pub fn new(point: &PointBrdf, n: [f64; 3], wo: [f64; 3], cache: &'a mut RowCache) -> PixelBrdf<'a> {
        match point {
            PointBrdf::Lambertian(rho) => PixelBrdf::Lambertian(rho.map(|r| r / PI)),
            PointBrdf::Material(m) => PixelBrdf::Material(MaterialAtPixel::new(m, n, wo, cache)),
        }
    }

    /// True when f is the same for every ωi above the horizon (so a cluster's
    /// ∫ L ω dω can be used whole).
    pub fn lambertian(&self) -> Option<[f64; 3]> {
        match self {
            PixelBrdf::Lambertian(k) => Some(*k),
            PixelBrdf::Material(_) => None,
        }
    }

    /// f(ωi) given μi = n·ωi > 0 (the caller has tested it).
    #[inline]
    pub fn eval(&self, wi: [f64; 3], mu_i: f64) -> [f64; 3] {
        match self {
            PixelBrdf::Lambertian(k) => *k,
            PixelBrdf::Material(m) => m.eval(wi, mu_i),
        }
    }
}

impl<'a> MaterialAtPixel<'a> {
    fn new(m: &Material, n: [f64; 3], wo: [f64; 3], cache: &'a mut RowCache) -> MaterialAtPixel<'a> {
        let (alpha, f0, albedo) = (m.alpha(), m.f0(), m.albedo());
        let mu_o = dot(n, wo);
        let avg = SpecTable::get().average_albedo(alpha, f0);
        let e_o = m.specular_albedo(mu_o);
        let k_diffuse = [0, 1, 2].map(|c| {
            let inv = if 1.0 - avg[c] < 1e-12 { 0.0 } else { 1.0 / (1.0 - avg[c]) };
            albedo[c] / PI * (1.0 - e_o[c]) * inv
        });
        MaterialAtPixel { n, wo, mu_o, lambda_o: ggx_lambda(alpha, mu_o), alpha, f0, k_diffuse, row: cache.row(alpha) }
    }

    /// (A, B) at μ by Catmull–Rom in √μ over the row (spec_table.rs's rule).
    #[inline]
    fn parts(&self, mu: f64) -> (f64, f64) {
        let last = (ROW_NODES - 1) as f64;
        let x = mu.clamp(0.0, 1.0).sqrt() * last;
        let k = (x.floor() as usize).min(ROW_NODES - 2);
        let t = (x - k as f64).clamp(0.0, 1.0);
        let (t2, t3) = (t * t, t * t * t);
        let w = [(-t3 + 2.0 * t2 - t) / 2.0, (3.0 * t3 - 5.0 * t2 + 2.0) / 2.0, (-3.0 * t3 + 4.0 * t2 + t) / 2.0, (t3 - t2) / 2.0];
        let row = self.row;
        let node = |i: isize| -> (f64, f64) {
            let n = ROW_NODES as isize;
            if i < 0 {
                (2.0 * row[0].0 - row[1].0, 2.0 * row[0].1 - row[1].1)
            } else if i >= n {
                let (p, q) = (row[(n - 1) as usize], row[(n - 2) as usize]);
                (2.0 * p.0 - q.0, 2.0 * p.1 - q.1)
            } else {
                row[i as usize]
            }
        };
        let mut out = (0.0, 0.0);
        for (i, wi) in w.iter().enumerate() {
            let p = node(k as isize - 1 + i as isize);
            out.0 += wi * p.0;
            out.1 += wi * p.1;
        }
        out
    }

    #[inline]
    fn eval(&self, wi: [f64; 3], mu_i: f64) -> [f64; 3] {
        if !(mu_i > 0.0 && self.mu_o > 0.0) {
            return [0.0; 3];
        }
        let (a, b) = self.parts(mu_i);
        let mut f = [0, 1, 2].map(|c| self.k_diffuse[c] * (1.0 - (self.f0[c] * a + b).clamp(0.0, 1.0)));
        let h = [wi[0] + self.wo[0], wi[1] + self.wo[1], wi[2] + self.wo[2]];
        let len = dot(h, h).sqrt();
        if !(len > 0.0) {
            return f;
        }
        let h = h.map(|x| x / len);
        let (c_i, c_o) = (dot(wi, h), dot(self.wo, h));
        if !(c_i > 0.0 && c_o > 0.0) {
            return f;
        }
        let g2 = 1.0 / (1.0 + ggx_lambda(self.alpha, mu_i) + self.lambda_o);
        let common = ggx_d(self.alpha, dot(self.n, h)) * g2 / (4.0 * mu_i * self.mu_o);
        let m = (1.0 - (0.5 * (c_i + c_o)).clamp(0.0, 1.0)).clamp(0.0, 1.0);
        let w = m * m * m * m * m;
        for (fc, f0) in f.iter_mut().zip(self.f0) {
            *fc += (f0 * (1.0 - w) + w) * common;
        }
        f
    }
}

/// Nodes of Preview's fine (A, B) row: s = k/(FINE_NODES − 1), linear between nodes.
/// Linear interpolation of the Catmull–Rom curve at 1/256 spacing errs by about
/// h²/8 · |A''| ≈ 2e-6 · |A''|, far below Preview's 1 % budget.
pub(crate) const FINE_NODES: usize = 257;

/// A worker's cache of Preview's fine row for the last α (the f32 light loop reads
/// (A, B) with two loads and a lerp instead of a four-node spline).
#[derive(Default)]
pub(crate) struct FineRow {
    alpha: Option<f64>,
    nodes: Vec<[f32; 2]>,
}

/// The pixel's material in f32 for Preview's light loop (preview.rs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MaterialF32 {
    pub n: [f32; 3],
    pub wo: [f32; 3],
    pub mu_o: f32,
    pub lambda_o: f32,
    pub alpha2: f32,
    pub f0: [f32; 3],
    pub k_diffuse: [f32; 3],
}

impl MaterialAtPixel<'_> {
    /// The pixel factors in f32, and the fine (A, B) row of this α (made when α changes).
    pub(crate) fn to_f32<'c>(&self, fine: &'c mut FineRow) -> (MaterialF32, &'c [[f32; 2]; FINE_NODES]) {
        if fine.alpha != Some(self.alpha) || fine.nodes.len() != FINE_NODES {
            fine.nodes = (0..FINE_NODES)
                .map(|k| {
                    let s = k as f64 / (FINE_NODES - 1) as f64;
                    let (a, b) = self.parts(s * s);
                    [a as f32, b as f32]
                })
                .collect();
            fine.alpha = Some(self.alpha);
        }
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        let params = MaterialF32 {
            n: f(self.n),
            wo: f(self.wo),
            mu_o: self.mu_o as f32,
            lambda_o: self.lambda_o as f32,
            alpha2: (self.alpha * self.alpha) as f32,
            f0: f(self.f0),
            k_diffuse: f(self.k_diffuse),
        };
        // The length was just made FINE_NODES; a mismatch cannot happen.
        let nodes: &[[f32; 2]; FINE_NODES] = fine.nodes.as_slice().try_into().unwrap_or(&[[0.0; 2]; FINE_NODES]);
        (params, nodes)
    }
}
