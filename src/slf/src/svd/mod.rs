//! Brand's online SVD (seed §3.3, with the corrections of image-formation.md).
//!
//! Columns are images of a patch (rows: the patch's samples × channels), added one at
//! a time. The factorisation `A ≈ U S Vᵀ` keeps a working rank of `2r` so that
//! directions that are minor early and major later are not lost, and answers at rank
//! `r`. `U` is stored in `f32`; its orthogonality is kept by Gram–Schmidt twice per
//! update and a QR re-orthonormalisation every so many updates.
//!
//! - `online.rs`: the update, truncation, re-orthonormalisation, reconstruction.
//! - `impute.rs`: columns with missing entries (occluded, saturated, masked samples).
//! - `refine.rs`: their hidden entries filled again at `finish` from every image kept.
//! - `batch.rs`: the batch SVD the online one is judged against.

mod batch;
pub mod checks;
mod error;
mod impute;
mod online;
mod refine;

#[cfg(test)]
mod tests;

pub use batch::{batch_rank_r, relative_error};
pub use error::SvdError;
pub use impute::Incorporated;
pub use online::{OnlineSvd, OnlineSvdConfig, Orthogonalisation};
