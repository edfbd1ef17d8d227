//! `A ⊗ B` of two Hadamard matrices is Hadamard: `(A⊗B)ᵀ(A⊗B) = AᵀA ⊗ BᵀB = ab I`.

use super::SignMatrix;

pub(crate) fn kronecker(left: &SignMatrix, right: &SignMatrix) -> SignMatrix {
    left.kronecker(right)
}
