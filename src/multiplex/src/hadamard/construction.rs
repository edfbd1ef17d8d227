//! The constructions, named so a report can say which made each matrix.

use std::fmt;

use super::{galois, kronecker, normalise, paley, sylvester, SignMatrix};

/// `q = prime^exponent`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PrimePower {
    pub prime: u32,
    pub exponent: u32,
}

impl PrimePower {
    /// `q`, or `None` on overflow.
    pub fn value(self) -> Option<usize> {
        (self.prime as usize).checked_pow(self.exponent)
    }
}

impl fmt::Display for PrimePower {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.value() {
            Some(q) if self.exponent == 1 => write!(f, "{q}"),
            Some(q) => write!(f, "{q} = {}^{}", self.prime, self.exponent),
            None => write!(f, "{}^{}", self.prime, self.exponent),
        }
    }
}

/// How a Hadamard matrix was made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Construction {
    /// `H_{2n} = [[H, H], [H, −H]]` from `H_1 = [1]`: order `2^log2_order`.
    Sylvester { log2_order: u32 },
    /// Paley I: `q ≡ 3 (mod 4)` a prime power, order `q + 1`.
    PaleyI { q: PrimePower },
    /// Paley II: `q ≡ 1 (mod 4)` a prime power, order `2(q + 1)`.
    PaleyII { q: PrimePower },
    /// `left ⊗ right`, order the product of theirs.
    Kronecker {
        left: Box<Construction>,
        right: Box<Construction>,
    },
}

impl Construction {
    /// The order of the matrix it makes (`None` on overflow).
    pub fn order(&self) -> Option<usize> {
        match self {
            Construction::Sylvester { log2_order } => 1usize.checked_shl(*log2_order),
            Construction::PaleyI { q } => q.value()?.checked_add(1),
            Construction::PaleyII { q } => q.value()?.checked_add(1)?.checked_mul(2),
            Construction::Kronecker { left, right } => left.order()?.checked_mul(right.order()?),
        }
    }
}

impl fmt::Display for Construction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Construction::Sylvester { log2_order } => write!(f, "Sylvester 2^{log2_order}"),
            Construction::PaleyI { q } => write!(f, "Paley I q={q}"),
            Construction::PaleyII { q } => write!(f, "Paley II q={q}"),
            Construction::Kronecker { left, right } => write!(f, "Kronecker ({left}) ⊗ ({right})"),
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum HadamardError {
    #[error("{construction}: q = {q} is not a prime power")]
    NotPrimePower {
        construction: &'static str,
        q: PrimePower,
    },
    #[error("{construction}: q = {q} must be ≡ {residue} (mod 4)")]
    WrongResidue {
        construction: &'static str,
        q: PrimePower,
        residue: usize,
    },
    #[error("construction {0} has an order too large to build")]
    TooLarge(String),
}

/// Upper bound on what `build_hadamard` will allocate (an order-4096 matrix of `i32`
/// is 64 MiB), and on the orders `hadamard` searches.
pub const MAX_HADAMARD_ORDER: usize = 4096;

/// Builds the normalised Hadamard matrix a construction describes.
pub fn build_hadamard(construction: &Construction) -> Result<SignMatrix, HadamardError> {
    match construction.order() {
        Some(order) if order <= MAX_HADAMARD_ORDER => {}
        _ => return Err(HadamardError::TooLarge(construction.to_string())),
    }
    let matrix = match construction {
        Construction::Sylvester { log2_order } => sylvester::sylvester(*log2_order),
        Construction::PaleyI { q } => {
            let field = paley_field("Paley I", *q, 3)?;
            paley::paley_one(&field)
        }
        Construction::PaleyII { q } => {
            let field = paley_field("Paley II", *q, 1)?;
            paley::paley_two(&field)
        }
        Construction::Kronecker { left, right } => {
            kronecker::kronecker(&build_hadamard(left)?, &build_hadamard(right)?)
        }
    };
    Ok(normalise(&matrix))
}

fn paley_field(
    construction: &'static str,
    q: PrimePower,
    residue: usize,
) -> Result<galois::GaloisField, HadamardError> {
    let field =
        galois::GaloisField::new(q).ok_or(HadamardError::NotPrimePower { construction, q })?;
    if field.size() % 4 != residue {
        return Err(HadamardError::WrongResidue {
            construction,
            q,
            residue,
        });
    }
    Ok(field)
}
