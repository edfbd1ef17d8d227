//! Per-frame exposures and per-sample variances of a design's frames.

use nalgebra::{DMatrix, DVector};

use crate::noise::{NoiseModel, PixelSample};

/// What the noise model says about each frame of one design.
#[derive(Debug, Clone)]
pub(crate) struct FrameNoise {
    pub exposures_secs: Vec<f64>,
    /// `σ²_{p,j}`: samples × frames, (e/s)².
    pub variance: DMatrix<f64>,
    pub lit_frames: Vec<usize>,
    pub black_frames: Vec<usize>,
    /// Variance of the black estimate (mean of the black frames' rates) per sample:
    /// `Σ_{k∈black} σ²_{p,k} / N_black²`, from those frames' own noise.
    pub black_estimate_variance: Vec<f64>,
}

/// `rates[p][j] = Σ_u W̃_ju r_{p,u} + b_p`: the light each sample collects in each frame.
pub(crate) fn frame_light_rates(
    design_matrix: &DMatrix<f64>,
    samples: &[PixelSample],
) -> DMatrix<f64> {
    let unknowns = design_matrix.ncols();
    let component_rates = DMatrix::from_fn(samples.len(), unknowns, |p, u| {
        samples[p].component_rates_e_per_s[u]
    });
    let mut rates = component_rates * design_matrix.transpose();
    for (p, mut row) in rates.row_iter_mut().enumerate() {
        row.add_scalar_mut(samples[p].black_rate_e_per_s);
    }
    rates
}

/// Each frame's exposure: the requested one, at most the camera's maximum, and cut so
/// the brightest sample's expected electrons (light + dark) stay at or below
/// `full_well_fill_fraction × full_well_e`.
pub(crate) fn cut_exposures(
    requested_secs: &[f64],
    light_rates: &DMatrix<f64>,
    noise: &NoiseModel,
) -> Vec<f64> {
    let electron_limit = noise.full_well_fill_fraction * noise.full_well_e;
    requested_secs
        .iter()
        .enumerate()
        .map(|(j, &requested)| {
            let brightest = light_rates.column(j).max() + noise.dark_current_e_per_s;
            let saturation_limit = if brightest > 0.0 {
                electron_limit / brightest
            } else {
                f64::INFINITY
            };
            requested.min(noise.max_exposure_secs).min(saturation_limit)
        })
        .collect()
}

pub(crate) fn frame_noise(
    design_matrix: &DMatrix<f64>,
    requested_secs: &[f64],
    noise: &NoiseModel,
    samples: &[PixelSample],
) -> FrameNoise {
    let light_rates = frame_light_rates(design_matrix, samples);
    let exposures_secs = cut_exposures(requested_secs, &light_rates, noise);
    let variance = DMatrix::from_fn(samples.len(), design_matrix.nrows(), |p, j| {
        noise.rate_variance(light_rates[(p, j)], exposures_secs[j])
    });
    let (black_frames, lit_frames): (Vec<usize>, Vec<usize>) =
        (0..design_matrix.nrows()).partition(|&j| design_matrix.row(j).iter().all(|&x| x == 0.0));
    let black_count = black_frames.len() as f64;
    let black_estimate_variance = (0..samples.len())
        .map(|p| {
            if black_frames.is_empty() {
                0.0
            } else {
                black_frames.iter().map(|&k| variance[(p, k)]).sum::<f64>() / black_count.powi(2)
            }
        })
        .collect();
    FrameNoise {
        exposures_secs,
        variance,
        lit_frames,
        black_frames,
        black_estimate_variance,
    }
}

impl FrameNoise {
    /// `σ²_{p,j}` over the lit frames for one sample.
    pub fn lit_variance(&self, sample: usize) -> DVector<f64> {
        DVector::from_iterator(
            self.lit_frames.len(),
            self.lit_frames.iter().map(|&j| self.variance[(sample, j)]),
        )
    }

    /// The lit frames' variances averaged over the samples.
    pub fn mean_lit_variance(&self) -> DVector<f64> {
        let samples = self.variance.nrows() as f64;
        DVector::from_iterator(
            self.lit_frames.len(),
            self.lit_frames
                .iter()
                .map(|&j| self.variance.column(j).sum() / samples),
        )
    }

    pub fn mean_black_estimate_variance(&self) -> f64 {
        self.black_estimate_variance.iter().sum::<f64>() / self.black_estimate_variance.len() as f64
    }
}
