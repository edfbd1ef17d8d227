//! Normalised Hadamard matrices (first row and column all +1), the source of the
//! S-matrices that multiplexing uses (image-formation.md, Multiplexing).
//!
//! - `construction.rs`: which construction made a matrix, and building it.
//! - `sylvester.rs`, `paley.rs`, `kronecker.rs`: the constructions.
//! - `galois.rs`: GF(p^k), for Paley over prime powers (9, 25, 27, …).
//! - `search.rs`: `hadamard(order)`, a construction for every order it can.
//! - `check.rs`: `is_hadamard`, normalisation.

mod check;
mod construction;
mod galois;
mod kronecker;
mod paley;
mod search;
mod sylvester;

pub use check::{is_hadamard, is_normalised, normalise};
pub use construction::{
    build_hadamard, Construction, HadamardError, PrimePower, MAX_HADAMARD_ORDER,
};
pub use search::{find_construction, hadamard};

/// Entries ±1, stored as integers so that `HᵀH = nI` is checked exactly.
pub type SignMatrix = nalgebra::DMatrix<i32>;
