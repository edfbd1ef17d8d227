//! Per-component variances: the diagonal of `(W̃ᵀ Σ_p⁻¹ W̃)⁻¹` at each sample, for
//! diagnostics and for the seed's per-component gain. `Σ_p` includes the shared black
//! term. Only designs that separate every unknown have them.

use nalgebra::DVector;

use super::{checked_frame_noise, lit_rows, PredictionError};
use crate::design::Design;
use crate::noise::{NoiseModel, PixelSample};
use crate::unknowns::HdrTarget;

/// One vector per sample, indexed as the target's `UnknownSpace`, (e/s)².
pub fn component_variances(
    design: &Design,
    target: &HdrTarget,
    noise: &NoiseModel,
    samples: &[PixelSample],
) -> Result<Vec<DVector<f64>>, PredictionError> {
    let (matrix, frames) = checked_frame_noise(design, target, noise, samples)?;
    let lit_matrix = lit_rows(&matrix, &frames.lit_frames);
    let not_identifiable = || PredictionError::NotIdentifiable {
        design: design.name.clone(),
    };
    (0..samples.len())
        .map(|p| {
            let covariance = super::weights::lit_covariance(
                &frames.lit_variance(p),
                frames.black_estimate_variance[p],
            );
            let whitened = covariance
                .cholesky()
                .ok_or(PredictionError::NotPositiveDefinite {
                    design: design.name.clone(),
                })?
                .l()
                .solve_lower_triangular(&lit_matrix)
                .ok_or_else(not_identifiable)?;
            let information = whitened.transpose() * whitened;
            let inverse = information
                .cholesky()
                .ok_or_else(not_identifiable)?
                .inverse();
            Ok(inverse.diagonal())
        })
        .collect()
}
