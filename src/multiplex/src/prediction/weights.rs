//! The best weights for a design: minimise `wᵀ Σ w` subject to `W̃ᵀ w = c`.
//!
//! With `Σ = L Lᵀ`, `B = L⁻¹ W̃` and `v = Lᵀ w` the problem is the minimum-norm
//! solution of `Bᵀ v = c`, `v = (Bᵀ)⁺ c`, i.e. `w = Σ⁻¹ W̃ (W̃ᵀ Σ⁻¹ W̃)⁺ c`. The
//! pseudo-inverse makes it work when `W̃ᵀ Σ⁻¹ W̃` is singular (all regions per level:
//! more unknowns than frames) as long as `c` is in the row space of `W̃`; when it is
//! not, no weights make `H` and the design is infeasible.
//!
//! The whitened columns are scaled to unit norm before the solve (the top level's
//! `c ≈ 10³` and the bottom's `10⁻²` then weigh alike in the rank decision), and the
//! result is checked per unknown: `|(W̃ᵀw)_u − c_u| ≤ tolerance · |c_u|`.

use nalgebra::{DMatrix, DVector};

use super::min_norm::min_norm_solution;

/// Constraint residuals above this fraction of `|c_u|` (of `max |c|` where `c_u = 0`)
/// make a design infeasible.
const FEASIBILITY_TOLERANCE: f64 = 1e-8;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum WeightFailure {
    /// `c` is not in the row space; the worst residual relative to its `|c_u|`.
    Infeasible {
        worst_relative_residual: f64,
    },
    NotPositiveDefinite,
}

/// `covariance` is the lit frames' covariance (`n × n`), `lit_matrix` their rows of `W̃`.
pub(crate) fn optimal_weights(
    lit_matrix: &DMatrix<f64>,
    covariance: &DMatrix<f64>,
    coefficients: &DVector<f64>,
) -> Result<DVector<f64>, WeightFailure> {
    let largest = coefficients.amax();
    if largest == 0.0 {
        return Ok(DVector::zeros(lit_matrix.nrows()));
    }
    let cholesky = covariance
        .clone()
        .cholesky()
        .ok_or(WeightFailure::NotPositiveDefinite)?;
    let lower = cholesky.l();
    let mut whitened = lower
        .solve_lower_triangular(lit_matrix)
        .ok_or(WeightFailure::NotPositiveDefinite)?;
    // Unit columns: (B E)ᵀ v = E c has the same solutions v as Bᵀ v = c.
    let mut target = coefficients.clone();
    for (u, mut column) in whitened.column_iter_mut().enumerate() {
        let norm = column.norm();
        if norm > 0.0 {
            column /= norm;
            target[u] /= norm;
        }
    }
    let v = min_norm_solution(&whitened, &target);
    let weights = lower
        .tr_solve_lower_triangular(&v)
        .ok_or(WeightFailure::NotPositiveDefinite)?;

    let made = lit_matrix.transpose() * &weights;
    let worst_relative_residual = (0..coefficients.len())
        .map(|u| {
            let c = coefficients[u];
            (made[u] - c).abs() / if c != 0.0 { c.abs() } else { largest }
        })
        // Keeps a NaN (f64::max would drop it): a NaN residual is infeasible too.
        .fold(
            0.0,
            |worst, r| if r.is_nan() || r > worst { r } else { worst },
        );
    if worst_relative_residual.is_nan() || worst_relative_residual > FEASIBILITY_TOLERANCE {
        return Err(WeightFailure::Infeasible {
            worst_relative_residual,
        });
    }
    Ok(weights)
}

/// `diag(d) + v 11ᵀ`: independent frames plus the shared black estimate.
pub(crate) fn lit_covariance(
    frame_variance: &DVector<f64>,
    black_estimate_variance: f64,
) -> DMatrix<f64> {
    let n = frame_variance.len();
    DMatrix::from_fn(n, n, |i, j| {
        black_estimate_variance + if i == j { frame_variance[i] } else { 0.0 }
    })
}
