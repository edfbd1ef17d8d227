//! Exact checks, in integers.

use super::SignMatrix;

/// Square, entries ±1, and `HᵀH = nI` exactly.
pub fn is_hadamard(matrix: &SignMatrix) -> bool {
    let n = matrix.nrows();
    if matrix.ncols() != n || matrix.iter().any(|&x| x != 1 && x != -1) {
        return false;
    }
    let wide = matrix.map(i64::from);
    let gram = wide.transpose() * &wide;
    gram == nalgebra::DMatrix::<i64>::identity(n, n) * (n as i64)
}

/// First row and first column all +1.
pub fn is_normalised(matrix: &SignMatrix) -> bool {
    matrix.nrows() > 0
        && matrix.row(0).iter().all(|&x| x == 1)
        && matrix.column(0).iter().all(|&x| x == 1)
}

/// Negates columns, then rows, so the first row and column are +1. Sign changes of rows
/// and columns keep a Hadamard matrix Hadamard.
pub fn normalise(matrix: &SignMatrix) -> SignMatrix {
    let mut out = matrix.clone();
    if out.nrows() == 0 || out.ncols() == 0 {
        return out;
    }
    for j in 0..out.ncols() {
        if out[(0, j)] < 0 {
            out.column_mut(j).neg_mut();
        }
    }
    for i in 0..out.nrows() {
        if out[(i, 0)] < 0 {
            out.row_mut(i).neg_mut();
        }
    }
    out
}
