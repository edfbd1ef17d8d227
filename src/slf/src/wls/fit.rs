//! One surface point's function of the view direction: local weighted least-squares
//! fits at fixed centres, updated one sample at a time, evaluated as a partition of
//! unity.
//!
//! Per centre `i` with basis `b` (relative to the centre) and weights
//! `φᵢ(x) = wendland(‖x − cᵢ‖, h)`:
//!
//! ```text
//! Aᵢ += φᵢ(x) b bᵀ,   Fᵢ += φᵢ(x) b fᵀ         (one sample: a rank-one update)
//! coefᵢ = Aᵢ⁻¹ Fᵢ                               (§4.3.4: c = (BᵀΦB)⁻¹ BᵀΦ f)
//! f̂(x) = Σᵢ φᵢ(x) pᵢ(x) / Σᵢ φᵢ(x)              (normalised after interpolation)
//! ```
//!
//! A centre with too few samples for its basis falls back to a constant (its weighted
//! mean) rather than extrapolating a badly determined polynomial; a centre with no
//! samples takes no part.

use nalgebra::{DMatrix, DVector};

use super::basis::Basis;
use super::disk::disk_from_direction;
use super::error::WlsError;
use super::wendland::wendland_c2;

#[derive(Debug, Clone, PartialEq)]
pub struct PointFitConfig {
    pub basis: Basis,
    /// Support radius `h` on the disk.
    pub support: f64,
    pub centres: Vec<[f64; 2]>,
}

/// Each centre's normal equations, packed: the lower triangle of `A` (row-major,
/// `n(n+1)/2` entries), then `F` (`3 × n`, channel-major), then the summed weight — for
/// the linear basis 16 values a centre, so a 35 000-vertex mesh with 64 centres a vertex
/// holds its fits in under 300 MB. Coefficients are solved when evaluated (a 3 × 3 or
/// 6 × 6 Cholesky), not stored.
#[derive(Debug, Clone)]
pub struct PointFit {
    basis: Basis,
    support: f64,
    at: Vec<[f64; 2]>,
    /// `stride` values per centre (see above).
    sums: Vec<f64>,
    samples: Vec<u32>,
}

fn packed_len(n: usize) -> usize {
    n * (n + 1) / 2
}

fn stride(n: usize) -> usize {
    packed_len(n) + 3 * n + 1
}

/// The partition of unity at disk position `x`: `Σ φᵢ pᵢ(x) / Σ φᵢ` over the centres
/// that have coefficients (`None`: no data), each `pᵢ` evaluated relative to its centre
/// in support units. Shared by the live fit and the SLF file's reader, so the two
/// evaluate alike.
pub fn blend(basis: Basis, support: f64, x: [f64; 2], centres: impl Iterator<Item = ([f64; 2], Option<[[f64; 6]; 3]>)>) -> Option<[f64; 3]> {
    blend_cells(basis, x, centres.map(|(at, coef)| (at, support, coef)))
}

/// [`blend`] with a support per centre: a quadtree's cells (`QuadtreeFit::cut_cells`),
/// each polynomial relative to its own centre in its own support's units.
pub fn blend_cells(basis: Basis, x: [f64; 2], centres: impl Iterator<Item = ([f64; 2], f64, Option<[[f64; 6]; 3]>)>) -> Option<[f64; 3]> {
    let mut sum = [0.0; 3];
    let mut wsum = 0.0;
    let mut b = [0.0; 6];
    let n = basis.len();
    for (at, support, coef) in centres {
        let Some(coef) = coef else { continue };
        let (dx, dy) = ((x[0] - at[0]) / support, (x[1] - at[1]) / support);
        let phi = wendland_c2((dx * dx + dy * dy).sqrt(), 1.0);
        if phi <= 0.0 {
            continue;
        }
        basis.eval(dx, dy, &mut b);
        for (s, row) in sum.iter_mut().zip(&coef) {
            *s += phi * (0..n).map(|t| row[t] * b[t]).sum::<f64>();
        }
        wsum += phi;
    }
    (wsum > 0.0).then(|| sum.map(|s| s / wsum))
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Samples a centre needs, per basis function, before its polynomial is trusted.
const SAMPLES_PER_BASIS_FUNCTION: u32 = 2;

impl PointFit {
    pub fn new(config: PointFitConfig) -> Result<Self, WlsError> {
        if !(config.support.is_finite() && config.support > 0.0) {
            return Err(WlsError::Support(config.support));
        }
        if config.centres.is_empty() {
            return Err(WlsError::Layout(0));
        }
        let count = config.centres.len();
        Ok(PointFit { basis: config.basis, support: config.support, sums: vec![0.0; count * stride(config.basis.len())], samples: vec![0; count], at: config.centres })
    }

    /// Add one observation: the view direction in the point's local frame (z = normal)
    /// and its RGB radiance, with an extra weight (e.g. 1 / variance; 1 if none).
    pub fn add(&mut self, local_dir: [f64; 3], value: [f64; 3], weight: f64) -> Result<(), WlsError> {
        let x = disk_from_direction(local_dir).ok_or(WlsError::Direction(local_dir))?;
        if !value.iter().all(|v| v.is_finite()) {
            return Err(WlsError::Value(value));
        }
        self.add_disk(x, value, weight);
        Ok(())
    }

    pub(super) fn add_disk(&mut self, x: [f64; 2], value: [f64; 3], weight: f64) {
        let h = self.support;
        let n = self.basis.len();
        let (pl, st) = (packed_len(n), stride(n));
        let mut b = [0.0; 6];
        for (k, at) in self.at.iter().enumerate() {
            let (dx, dy) = ((x[0] - at[0]) / h, (x[1] - at[1]) / h);
            let r2 = dx * dx + dy * dy;
            // Outside the support (most centres): no weight, nothing to do.
            if !(r2 < 1.0) {
                continue;
            }
            let phi = wendland_c2(r2.sqrt(), 1.0) * weight;
            if phi <= 0.0 {
                continue;
            }
            self.basis.eval(dx, dy, &mut b);
            let c = &mut self.sums[k * st..(k + 1) * st];
            let mut idx = 0;
            for i in 0..n {
                let pb = phi * b[i];
                for bj in &b[..=i] {
                    c[idx] += pb * bj;
                    idx += 1;
                }
            }
            for (ch, v) in value.iter().enumerate() {
                for i in 0..n {
                    c[pl + ch * n + i] += phi * b[i] * v;
                }
            }
            c[st - 1] += phi;
            self.samples[k] += 1;
        }
    }

    /// Centre `k`'s coefficients (`[channel][term]`, terms past the basis 0); `None`
    /// when it has no samples.
    fn solve(&self, k: usize) -> Option<[[f64; 6]; 3]> {
        let samples = self.samples[k];
        if samples == 0 {
            return None;
        }
        let n = self.basis.len();
        let (pl, st) = (packed_len(n), stride(n));
        let c = &self.sums[k * st..(k + 1) * st];
        let weight = c[st - 1];
        let mut coef = [[0.0; 6]; 3];
        let solved = samples >= SAMPLES_PER_BASIS_FUNCTION * n as u32 && {
            let a = DMatrix::from_fn(n, n, |i, j| {
                let (i, j) = if i >= j { (i, j) } else { (j, i) };
                c[packed_len(i) + j]
            });
            match a.cholesky() {
                Some(chol) => {
                    for (ch, row) in coef.iter_mut().enumerate() {
                        let rhs = DVector::from_column_slice(&c[pl + ch * n..pl + (ch + 1) * n]);
                        let x = chol.solve(&rhs);
                        row[..n].copy_from_slice(x.as_slice());
                    }
                    coef.iter().flatten().all(|v| v.is_finite())
                }
                None => false,
            }
        };
        if !solved {
            // The weighted mean: the constant term of the same fit.
            coef = [[0.0; 6]; 3];
            for (ch, row) in coef.iter_mut().enumerate() {
                row[0] = c[pl + ch * n] / weight;
            }
        }
        Some(coef)
    }

    /// The fitted radiance toward `local_dir`; `None` where no centre near it has data.
    pub fn eval(&mut self, local_dir: [f64; 3]) -> Option<[f64; 3]> {
        let x = disk_from_direction(local_dir)?;
        self.eval_disk(x)
    }

    pub(super) fn eval_disk(&mut self, x: [f64; 2]) -> Option<[f64; 3]> {
        let h = self.support;
        blend(self.basis, h, x, self.at.iter().enumerate().map(|(k, at)| (*at, if dist(x, *at) < h { self.solve(k) } else { None })))
    }

    /// Every centre's solved coefficients (`[channel][term]`, terms past the basis 0)
    /// and its summed weight (0: no data, the centre takes no part), in layout order:
    /// what the SLF file stores.
    pub fn solved_centres(&mut self) -> Vec<([[f64; 6]; 3], f64)> {
        let st = stride(self.basis.len());
        (0..self.at.len()).map(|k| self.solve(k).map_or(([[0.0; 6]; 3], 0.0), |coef| (coef, self.sums[(k + 1) * st - 1]))).collect()
    }

    /// Samples seen by the best-covered centre (a cheap measure of how much data there is).
    pub fn max_centre_samples(&self) -> u32 {
        self.samples.iter().copied().max().unwrap_or(0)
    }
}
