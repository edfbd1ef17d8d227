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

use nalgebra::{Matrix3x6, Matrix6};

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

#[derive(Debug, Clone)]
struct Centre {
    at: [f64; 2],
    a: Matrix6<f64>,
    f: Matrix3x6<f64>,
    weight: f64,
    samples: u32,
    /// Solved coefficients per channel (rows), if current.
    coef: Option<Matrix3x6<f64>>,
}

#[derive(Debug, Clone)]
pub struct PointFit {
    basis: Basis,
    support: f64,
    centres: Vec<Centre>,
}

/// The partition of unity at disk position `x`: `Σ φᵢ pᵢ(x) / Σ φᵢ` over the centres
/// that have coefficients (`None`: no data), each `pᵢ` evaluated relative to its centre
/// in support units. Shared by the live fit and the SLF file's reader, so the two
/// evaluate alike.
pub fn blend(basis: Basis, support: f64, x: [f64; 2], centres: impl Iterator<Item = ([f64; 2], Option<[[f64; 6]; 3]>)>) -> Option<[f64; 3]> {
    let mut sum = [0.0; 3];
    let mut wsum = 0.0;
    let mut b = [0.0; 6];
    let n = basis.len();
    for (at, coef) in centres {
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
        let centres = config
            .centres
            .iter()
            .map(|c| Centre { at: *c, a: Matrix6::zeros(), f: Matrix3x6::zeros(), weight: 0.0, samples: 0, coef: None })
            .collect();
        Ok(PointFit { basis: config.basis, support: config.support, centres })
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
        let mut b = [0.0; 6];
        for c in self.centres.iter_mut() {
            let (dx, dy) = ((x[0] - c.at[0]) / h, (x[1] - c.at[1]) / h);
            let phi = wendland_c2((dx * dx + dy * dy).sqrt(), 1.0) * weight;
            if phi <= 0.0 {
                continue;
            }
            self.basis.eval(dx, dy, &mut b);
            for i in 0..n {
                for j in 0..n {
                    c.a[(i, j)] += phi * b[i] * b[j];
                }
                for (ch, v) in value.iter().enumerate() {
                    c.f[(ch, i)] += phi * b[i] * v;
                }
            }
            c.weight += phi;
            c.samples += 1;
            c.coef = None;
        }
    }

    fn solve(basis: Basis, c: &mut Centre) {
        if c.coef.is_some() || c.samples == 0 {
            return;
        }
        let n = basis.len();
        let mut coef = Matrix3x6::zeros();
        let solved = c.samples >= SAMPLES_PER_BASIS_FUNCTION * n as u32 && {
            let a = c.a.view((0, 0), (n, n)).into_owned();
            match a.cholesky() {
                Some(chol) => {
                    for ch in 0..3 {
                        let rhs = c.f.row(ch).columns(0, n).transpose().into_owned();
                        let x = chol.solve(&rhs);
                        for i in 0..n {
                            coef[(ch, i)] = x[i];
                        }
                    }
                    coef.iter().all(|v| v.is_finite())
                }
                None => false,
            }
        };
        if !solved {
            // The weighted mean: the constant term of the same fit.
            coef = Matrix3x6::zeros();
            for ch in 0..3 {
                coef[(ch, 0)] = c.f[(ch, 0)] / c.weight;
            }
        }
        c.coef = Some(coef);
    }

    /// The fitted radiance toward `local_dir`; `None` where no centre near it has data.
    pub fn eval(&mut self, local_dir: [f64; 3]) -> Option<[f64; 3]> {
        let x = disk_from_direction(local_dir)?;
        self.eval_disk(x)
    }

    pub(super) fn eval_disk(&mut self, x: [f64; 2]) -> Option<[f64; 3]> {
        let h = self.support;
        for c in self.centres.iter_mut() {
            if c.samples > 0 && dist(x, c.at) < h {
                Self::solve(self.basis, c);
            }
        }
        blend(self.basis, h, x, self.centres.iter().map(|c| (c.at, if c.samples == 0 { None } else { c.coef.as_ref().map(|m| std::array::from_fn(|ch| std::array::from_fn(|t| m[(ch, t)]))) })))
    }

    /// Every centre's solved coefficients (`[channel][term]`, terms past the basis 0)
    /// and its summed weight (0: no data, the centre takes no part), in layout order:
    /// what the SLF file stores.
    pub fn solved_centres(&mut self) -> Vec<([[f64; 6]; 3], f64)> {
        let basis = self.basis;
        self.centres
            .iter_mut()
            .map(|c| {
                if c.samples == 0 {
                    return ([[0.0; 6]; 3], 0.0);
                }
                Self::solve(basis, c);
                let m = c.coef.as_ref().expect("solved above");
                (std::array::from_fn(|ch| std::array::from_fn(|t| m[(ch, t)])), c.weight)
            })
            .collect()
    }

    /// Samples seen by the best-covered centre (a cheap measure of how much data there is).
    pub fn max_centre_samples(&self) -> u32 {
        self.centres.iter().map(|c| c.samples).max().unwrap_or(0)
    }
}
