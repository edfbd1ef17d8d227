//! S-matrices (Harwit & Sloane): the 0/1 multiplexing codes of order m ≡ 3 (mod 4),
//! from a normalised Hadamard matrix of order m + 1 by dropping its first row and
//! column and mapping +1 → 0, −1 → 1. Each row lights (m + 1)/2 of the m sources.
//!
//! - `gain.rs`: the per-component SNR gain `√(m / tr((SᵀS)⁻¹))` and its check against
//!   `(m + 1)/(2√m)` over the orders image-formation.md lists.

mod gain;

pub use gain::{
    s_matrix_gain_error_max, s_matrix_gain_report, SMatrixGainRow, S_MATRIX_GAIN_CHECK_ORDERS,
};

use crate::hadamard::{find_construction, hadamard, is_normalised, Construction, SignMatrix};

/// An S-matrix of order `m` (entries 0/1) and the Hadamard construction behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct HadamardSMatrix {
    pub order_m: usize,
    pub entries: SignMatrix,
    pub construction: Construction,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SMatrixError {
    #[error("S-matrix order {order_m}: S-matrices exist only for m ≡ 3 (mod 4)")]
    OrderNotThreeModFour { order_m: usize },
    #[error("S-matrix order {order_m}: no Hadamard construction here reaches order {}", order_m + 1)]
    NoConstruction { order_m: usize },
    #[error("S-matrix order {order_m} (from {construction}): {reason}")]
    IdentityFails {
        order_m: usize,
        construction: String,
        reason: String,
    },
    #[error("no orders given")]
    NoOrders,
}

/// The S-matrix of order `m` from the construction `hadamard(m + 1)` picks, checked
/// with `check_s_matrix`.
pub fn s_matrix(order_m: usize) -> Result<HadamardSMatrix, SMatrixError> {
    if order_m % 4 != 3 {
        return Err(SMatrixError::OrderNotThreeModFour { order_m });
    }
    let (hadamard_matrix, construction) =
        hadamard(order_m + 1).ok_or(SMatrixError::NoConstruction { order_m })?;
    let s =
        s_matrix_from_hadamard(&hadamard_matrix).ok_or_else(|| SMatrixError::IdentityFails {
            order_m,
            construction: construction.to_string(),
            reason: "the Hadamard matrix is not normalised".into(),
        })?;
    let s = HadamardSMatrix {
        order_m,
        entries: s,
        construction,
    };
    check_s_matrix(&s)?;
    Ok(s)
}

/// `S[i][j] = (1 − H[i+1][j+1]) / 2`; `None` unless `H` is normalised.
pub fn s_matrix_from_hadamard(hadamard_matrix: &SignMatrix) -> Option<SignMatrix> {
    if !is_normalised(hadamard_matrix) || hadamard_matrix.nrows() != hadamard_matrix.ncols() {
        return None;
    }
    let m = hadamard_matrix.nrows() - 1;
    Some(SignMatrix::from_fn(m, m, |i, j| {
        (1 - hadamard_matrix[(i + 1, j + 1)]) / 2
    }))
}

/// `S` is 0/1 and `SᵀS = ((m+1)/4)(I + J)` exactly (checked as `4SᵀS = (m+1)(I+J)`).
pub fn check_s_matrix(s: &HadamardSMatrix) -> Result<(), SMatrixError> {
    let fail = |reason: String| SMatrixError::IdentityFails {
        order_m: s.order_m,
        construction: s.construction.to_string(),
        reason,
    };
    let m = s.order_m;
    if s.entries.nrows() != m || s.entries.ncols() != m {
        return Err(fail(format!(
            "shape {}×{}",
            s.entries.nrows(),
            s.entries.ncols()
        )));
    }
    if s.entries.iter().any(|&x| x != 0 && x != 1) {
        return Err(fail("an entry is neither 0 nor 1".into()));
    }
    let wide = s.entries.map(i64::from);
    let gram_times_four = (wide.transpose() * &wide) * 4;
    let expected =
        nalgebra::DMatrix::<i64>::from_fn(m, m, |i, j| (m as i64 + 1) * if i == j { 2 } else { 1 });
    if gram_times_four != expected {
        return Err(fail("SᵀS ≠ ((m+1)/4)(I + J)".into()));
    }
    Ok(())
}

/// The smallest S-matrix order `m ≥ regions` that a construction here reaches.
pub fn smallest_s_matrix_order_at_least(regions: usize) -> Option<usize> {
    (regions.max(3)..=regions.max(3).saturating_add(4096))
        .find(|&m| m % 4 == 3 && find_construction(m + 1).is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_light_half_plus_one_and_the_identity_holds() {
        for m in [3usize, 7, 11, 19, 23, 27, 35, 39, 43, 47, 51, 55, 59, 63] {
            let s = s_matrix(m).unwrap();
            for row in s.entries.row_iter() {
                assert_eq!(row.iter().sum::<i32>() as usize, m.div_ceil(2), "m = {m}");
            }
        }
    }

    #[test]
    fn bad_orders_and_broken_matrices_are_refused() {
        assert_eq!(
            s_matrix(9),
            Err(SMatrixError::OrderNotThreeModFour { order_m: 9 })
        );
        assert_eq!(
            s_matrix(5),
            Err(SMatrixError::OrderNotThreeModFour { order_m: 5 })
        );
        let mut s = s_matrix(7).unwrap();
        s.entries[(2, 3)] = 1 - s.entries[(2, 3)];
        assert!(matches!(
            check_s_matrix(&s),
            Err(SMatrixError::IdentityFails { .. })
        ));
    }

    #[test]
    fn smallest_orders_for_region_counts() {
        assert_eq!(smallest_s_matrix_order_at_least(9), Some(11));
        assert_eq!(smallest_s_matrix_order_at_least(7), Some(7));
        assert_eq!(smallest_s_matrix_order_at_least(1), Some(3));
    }
}
