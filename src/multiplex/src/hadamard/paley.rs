//! Paley's constructions from the quadratic character χ of GF(q).
//!
//! Jacobsthal matrix `Q[a][b] = χ(a − b)`: antisymmetric for `q ≡ 3 (mod 4)`, symmetric
//! for `q ≡ 1 (mod 4)`, with `QQᵀ = qI − J` and `QJ = 0`.

use super::{galois::GaloisField, SignMatrix};

fn jacobsthal(field: &GaloisField) -> SignMatrix {
    let q = field.size();
    SignMatrix::from_fn(q, q, |a, b| field.character(field.sub(a, b)))
}

/// Conference-style bordering `[[0, 1ᵀ], [border, Q]]` with the given border sign.
fn bordered(field: &GaloisField, border: i32) -> SignMatrix {
    let q = field.size();
    let jacobsthal = jacobsthal(field);
    SignMatrix::from_fn(q + 1, q + 1, |i, j| match (i, j) {
        (0, 0) => 0,
        (0, _) => 1,
        (_, 0) => border,
        _ => jacobsthal[(i - 1, j - 1)],
    })
}

/// Paley I, order `q + 1`: `H = I + [[0, 1ᵀ], [−1, Q]]` (skew-Hadamard).
pub(crate) fn paley_one(field: &GaloisField) -> SignMatrix {
    let skew = bordered(field, -1);
    let n = skew.nrows();
    skew + SignMatrix::identity(n, n)
}

/// Paley II, order `2(q + 1)`: from the symmetric conference matrix `C`,
/// `H = C ⊗ [[1, −1], [−1, −1]] + I ⊗ [[1, 1], [1, −1]]`.
pub(crate) fn paley_two(field: &GaloisField) -> SignMatrix {
    let conference = bordered(field, 1);
    let n = conference.nrows();
    let off_diagonal = SignMatrix::from_row_slice(2, 2, &[1, -1, -1, -1]);
    let on_diagonal = SignMatrix::from_row_slice(2, 2, &[1, 1, 1, -1]);
    conference.kronecker(&off_diagonal) + SignMatrix::identity(n, n).kronecker(&on_diagonal)
}
