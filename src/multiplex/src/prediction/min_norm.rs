//! The minimum-norm solution of `Bᵀ v = t` by Householder QR with column pivoting.
//!
//! nalgebra 0.35's SVD returns wrong singular values for rank-one inputs when vectors
//! are requested (dimforge/nalgebra#1172: a constant 7 × 7 matrix recomposes with a
//! 22 % error), which is exactly the all-regions design, so it is not used here.
//!
//! With `B P = Q R` (rank `r`), the minimum-norm solution lies in `range(B) =
//! span(Q_r)`: `v = Q [y; 0]` with `R_rᵀ y = (Pᵀ t)_{0..r}`, a forward substitution.
//! The other `U − r` equations are not used; the caller checks them (consistency).

use nalgebra::{DMatrix, DVector};

/// Columns whose remaining norm falls below this fraction of the largest column norm
/// are taken as dependent.
const RANK_TOLERANCE: f64 = 1e-10;

pub(crate) fn min_norm_solution(b: &DMatrix<f64>, t: &DVector<f64>) -> DVector<f64> {
    let (rows, cols) = b.shape();
    let mut a = b.clone();
    let mut permutation: Vec<usize> = (0..cols).collect();
    let mut reflectors: Vec<(DVector<f64>, f64)> = Vec::new();
    let largest_norm = (0..cols).map(|j| a.column(j).norm()).fold(0.0, f64::max);
    let steps = rows.min(cols);
    for k in 0..steps {
        let (pivot, pivot_norm) = (k..cols)
            .map(|j| (j, a.view((k, j), (rows - k, 1)).norm()))
            .fold((k, -1.0), |best, candidate| {
                if candidate.1 > best.1 {
                    candidate
                } else {
                    best
                }
            });
        if pivot_norm <= RANK_TOLERANCE * largest_norm || pivot_norm == 0.0 {
            break;
        }
        a.swap_columns(k, pivot);
        permutation.swap(k, pivot);
        // Householder reflector H = I − β u uᵀ mapping a[k.., k] to −sign·‖·‖ e₁.
        let x = a.view((k, k), (rows - k, 1)).clone_owned();
        let alpha = if x[0] >= 0.0 { -pivot_norm } else { pivot_norm };
        let mut u = DVector::from_column_slice(x.as_slice());
        u[0] -= alpha;
        let u_norm2 = u.norm_squared();
        let beta = if u_norm2 > 0.0 { 2.0 / u_norm2 } else { 0.0 };
        let mut trailing = a.view_mut((k, k), (rows - k, cols - k));
        let projections = trailing.tr_mul(&u) * beta;
        trailing.ger(-1.0, &u, &projections, 1.0);
        reflectors.push((u, beta));
    }
    let rank = reflectors.len();
    // Forward substitution: Σ_{k≤i} R[k, i] y_k = t[perm[i]] for i < r.
    let mut y = DVector::zeros(rows);
    for i in 0..rank {
        let partial: f64 = (0..i).map(|k| a[(k, i)] * y[k]).sum();
        y[i] = (t[permutation[i]] - partial) / a[(i, i)];
    }
    // v = H_0 H_1 ⋯ H_{r−1} [y; 0].
    for (k, (u, beta)) in reflectors.iter().enumerate().rev() {
        let mut tail = y.rows_mut(k, rows - k);
        let projection = beta * u.dot(&tail);
        tail.axpy(-projection, u, 1.0);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Full column rank: the textbook `B (BᵀB)⁻¹ t`, with a Cholesky solve.
    #[test]
    fn matches_the_normal_equations_when_full_rank() {
        let b = DMatrix::from_fn(7, 4, |i, j| {
            ((i * 3 + j * 5) % 7) as f64 - 2.5 + 0.1 * (i * j) as f64
        });
        let t = DVector::from_fn(4, |i, _| i as f64 - 1.3);
        let reference = &b * (b.transpose() * &b).cholesky().unwrap().solve(&t);
        let v = min_norm_solution(&b, &t);
        assert!((v - reference).amax() < 1e-12);
    }

    /// Rank-deficient (repeated columns, as all-regions gives): the solution satisfies
    /// consistent equations, lies in the column span, and is no longer than any other
    /// solution found by adding a null-space direction.
    #[test]
    fn rank_deficient_consistent_systems() {
        for n in [3usize, 7, 8, 15, 31] {
            let b = DMatrix::from_element(n, n, 0.1);
            let t = DVector::from_element(n, 1.0);
            let v = min_norm_solution(&b, &t);
            assert!((b.transpose() * &v - &t).amax() < 1e-12, "n = {n}");
            // Minimum norm for a constant matrix: v all equal, 1/(0.1 n).
            assert!(
                v.iter().all(|x| (x - 1.0 / (0.1 * n as f64)).abs() < 1e-12),
                "n = {n}"
            );
        }
        let mut b = DMatrix::from_fn(6, 5, |i, j| {
            ((i + 2 * j) % 5) as f64 + (i == j) as u8 as f64
        });
        let copy = b.column(1).clone_owned();
        b.set_column(3, &(copy * 2.0));
        let t = b.transpose() * DVector::from_fn(6, |i, _| (i as f64).sin());
        let v = min_norm_solution(&b, &t);
        assert!((b.transpose() * &v - &t).amax() < 1e-10);
        // In range(B): v is a combination of B's independent columns 0, 1, 2, 4.
        let span = DMatrix::from_columns(&[b.column(0), b.column(1), b.column(2), b.column(4)]);
        let c = (span.transpose() * &span)
            .cholesky()
            .unwrap()
            .solve(&(span.transpose() * &v));
        assert!((&span * c - &v).amax() < 1e-10);
    }
}
