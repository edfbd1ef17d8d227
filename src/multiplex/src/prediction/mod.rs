//! Predicted `var(H)` of a design under the noise model, and its best weights.
//!
//! One weight per frame for the whole image (not per pixel): the weights minimise the
//! MEAN over the pixel samples of `wᵀ Σ_p w`, which is `wᵀ Σ̄ w` with `Σ̄` the mean
//! covariance, subject to `W̃ᵀ w = c`. Black frames then get `−(Σ_lit w)/N_black`
//! each, so `H = Σ_j w_j z_j` over all frames, `z_j` the frame's linearised rate (one
//! weighted add per frame; the black estimate is the mean of the black frames).
//!
//! - `frame_noise.rs`: exposures (with the saturation cut) and per-frame variances.
//! - `weights.rs`: the constrained minimum-variance weights.
//! - `min_norm.rs`: the minimum-norm solve behind them (pivoted Householder QR).
//! - `components.rs`: per-component variances, for diagnostics.

mod components;
mod frame_noise;
mod min_norm;
mod weights;

pub use components::component_variances;

use nalgebra::{DMatrix, DVector};

use crate::design::{Design, DesignError};
use crate::noise::{validate_samples, NoiseError, NoiseModel, PixelSample};
use crate::unknowns::HdrTarget;
use frame_noise::{frame_noise, FrameNoise};
use weights::{lit_covariance, optimal_weights, WeightFailure};

/// What the noise model predicts for one design.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Each frame's exposure after the maximum and the saturation cut.
    pub exposures_secs: Vec<f64>,
    /// One weight per frame, black frames included: `H = Σ_j w_j z_j`.
    pub weights: DVector<f64>,
    /// `Σ w` over the lit frames (the black frames carry its negative).
    pub lit_weight_sum: f64,
    pub black_frame_count: usize,
    /// `var(H)` at each sample, (e/s)² in `H`'s units.
    pub var_h_per_sample: Vec<f64>,
    /// Mean of `var_h_per_sample`: what the weights minimise and designs are ranked by.
    pub var_h_pooled: f64,
    /// `10 (Σw)² / ‖w‖²` over the lit weights (see `black_frames_rule`).
    pub black_frames_recommended: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PredictionError {
    #[error(transparent)]
    Design(#[from] DesignError),
    #[error(transparent)]
    Noise(#[from] NoiseError),
    #[error("design {design:?}: lights nothing")]
    NoLitFrames { design: String },
    #[error(
        "design {design:?}: has no black frames, but the black light is not zero (sample {sample}: {black_rate_e_per_s} e/s)"
    )]
    NoBlackFrames {
        design: String,
        sample: usize,
        black_rate_e_per_s: f64,
    },
    #[error(
        "design {design:?}: cannot make H (c is not in its rows' span; worst relative residual {worst_relative_residual:.3e})"
    )]
    Infeasible {
        design: String,
        worst_relative_residual: f64,
    },
    #[error("design {design:?}: its unknowns cannot all be separated (W̃ᵀΣ⁻¹W̃ is singular)")]
    NotIdentifiable { design: String },
    #[error("design {design:?}: frame covariance is not positive definite")]
    NotPositiveDefinite { design: String },
}

/// The noise a design's frames carry, after checking every input.
pub(crate) fn checked_frame_noise(
    design: &Design,
    target: &HdrTarget,
    noise: &NoiseModel,
    samples: &[PixelSample],
) -> Result<(DMatrix<f64>, FrameNoise), PredictionError> {
    noise.validate()?;
    validate_samples(samples, target.space().unknown_count())?;
    let matrix = design.matrix(target.space())?;
    let requested: Vec<f64> = design.frames.iter().map(|f| f.exposure_secs).collect();
    let frames = frame_noise(&matrix, &requested, noise, samples);
    if frames.lit_frames.is_empty() {
        return Err(PredictionError::NoLitFrames {
            design: design.name.clone(),
        });
    }
    if frames.black_frames.is_empty() {
        if let Some((sample, s)) = samples
            .iter()
            .enumerate()
            .find(|(_, s)| s.black_rate_e_per_s > 0.0)
        {
            return Err(PredictionError::NoBlackFrames {
                design: design.name.clone(),
                sample,
                black_rate_e_per_s: s.black_rate_e_per_s,
            });
        }
    }
    Ok((matrix, frames))
}

pub(crate) fn lit_rows(matrix: &DMatrix<f64>, lit_frames: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(lit_frames.len(), matrix.ncols(), |i, u| {
        matrix[(lit_frames[i], u)]
    })
}

/// Predicts `var(H)` for a design and gives its weights.
pub fn predict(
    design: &Design,
    target: &HdrTarget,
    noise: &NoiseModel,
    samples: &[PixelSample],
) -> Result<Prediction, PredictionError> {
    let (matrix, frames) = checked_frame_noise(design, target, noise, samples)?;
    let lit_matrix = lit_rows(&matrix, &frames.lit_frames);
    // Unknowns known to be zero need no separating: their columns are left out.
    let active = target.active_unknowns();
    let (lit_matrix, c) = if active.len() == matrix.ncols() {
        (lit_matrix, target.coefficients().clone())
    } else {
        (
            DMatrix::from_fn(lit_matrix.nrows(), active.len(), |i, k| lit_matrix[(i, active[k])]),
            DVector::from_iterator(active.len(), active.iter().map(|&u| target.coefficients()[u])),
        )
    };
    let covariance = lit_covariance(
        &frames.mean_lit_variance(),
        frames.mean_black_estimate_variance(),
    );
    let lit_weights =
        optimal_weights(&lit_matrix, &covariance, &c).map_err(|failure| {
            match failure {
                WeightFailure::Infeasible {
                    worst_relative_residual,
                } => PredictionError::Infeasible {
                    design: design.name.clone(),
                    worst_relative_residual,
                },
                WeightFailure::NotPositiveDefinite => PredictionError::NotPositiveDefinite {
                    design: design.name.clone(),
                },
            }
        })?;

    let lit_weight_sum = lit_weights.sum();
    let black_frame_count = frames.black_frames.len();
    let mut weights = DVector::zeros(design.frames.len());
    for (i, &j) in frames.lit_frames.iter().enumerate() {
        weights[j] = lit_weights[i];
    }
    for &k in &frames.black_frames {
        weights[k] = -lit_weight_sum / black_frame_count as f64;
    }

    let squared_weights = lit_weights.map(|w| w * w);
    let var_h_per_sample: Vec<f64> = (0..samples.len())
        .map(|p| {
            squared_weights.dot(&frames.lit_variance(p))
                + lit_weight_sum.powi(2) * frames.black_estimate_variance[p]
        })
        .collect();
    let var_h_pooled = var_h_per_sample.iter().sum::<f64>() / samples.len() as f64;
    Ok(Prediction {
        exposures_secs: frames.exposures_secs,
        weights,
        lit_weight_sum,
        black_frame_count,
        var_h_per_sample,
        var_h_pooled,
        black_frames_recommended: black_frames_rule(lit_weights.as_slice()),
    })
}

/// `N_black ≳ 10 (Σw)² / ‖w‖²` (image-formation.md): with black frames as noisy as lit
/// ones, the black estimate then adds at most a tenth of the lit frames' variance.
/// Zero for zero weights.
pub fn black_frames_rule(lit_weights: &[f64]) -> f64 {
    let sum: f64 = lit_weights.iter().sum();
    let norm_squared: f64 = lit_weights.iter().map(|w| w * w).sum();
    if norm_squared == 0.0 {
        0.0
    } else {
        10.0 * sum * sum / norm_squared
    }
}

#[cfg(test)]
mod tests;
