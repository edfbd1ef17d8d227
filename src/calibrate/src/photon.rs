//! Photon transfer (EMVA 1288's method): the conversion gain `K` (electrons per count)
//! and the read noise, from pairs of flat-field exposures at levels from dark to near
//! saturation.
//!
//! Per pair: the mean of both frames, and the variance of their difference over two —
//! one frame's temporal variance with the fixed pattern (photo-response non-uniformity,
//! dark-signal non-uniformity, any flat-field shading) cancelled, since it is the same in
//! both frames. With `μ` the mean above the dark pair's mean, a linear camera gives
//!
//! ```text
//! σ²(μ) = σ_d²/K² + σ_q² + μ/K        σ_q² = 1/12 count² (rounding)
//! ```
//!
//! (photon shot noise is Poisson: its variance in electrons is its mean). The line is
//! fitted over the dark pair and every level in the linear range — levels whose mean is
//! within `saturation_margin` of the top, or with clipped samples, are left out — by
//! weighted least squares with weights `1/σ²(σ²)` (a sample variance's own variance is
//! `2σ⁴/(n − 1)`), iterated on the fitted line: an unweighted fit would let the noisy top
//! levels set the intercept. Then `K = 1/slope` and `σ_d = K √(intercept − σ_q²)`.
//!
//! `σ_d` is the temporal dark noise: read noise plus the shot noise of the dark current
//! collected in the exposure (`σ_d² = σ_read² + I_dark Δt`). Measured at a short
//! exposure (the bench's 1 ms: 0.02 e² against 25 e²) it is the read noise.
//!
//! Rounding's 1/12 count² (Sheppard's correction) is exact to far better than 1e-8 once
//! the noise spans a count; with σ_d/K = 2 counts it is 2 % of the intercept and 1 % of
//! the read noise, so it is subtracted, not neglected. Below half a count of dark noise
//! the correction no longer holds and the fit is refused.

use crate::error::CalibrateError;
use vilcap_scene::calibration::{PhotonTransfer, PHOTON_TRANSFER_FORMAT_VERSION};

/// Light levels in the linear range a fit needs at least (the dark pair besides).
pub const MIN_LINEAR_LEVELS: usize = 3;
/// Dark noise below this (count²) makes rounding's variance depend on the signal.
const MIN_DARK_VARIANCE_COUNTS2: f64 = 0.25;
const WEIGHT_ITERATIONS: usize = 4;

/// One pair of equal exposures reduced to what photon transfer needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairStats {
    /// Mean of both frames' counts, pedestal included.
    pub mean_counts: f64,
    /// `var(first − second) / 2`: one frame's temporal variance, fixed pattern cancelled.
    pub temporal_variance_counts2: f64,
    /// Photosites per frame.
    pub samples: usize,
    /// Fraction of all samples of both frames at 0 or at the saturation count.
    pub clipped_fraction: f64,
}

/// The statistics of a pair of frames of equal exposure and light.
pub fn pair_stats(first: &[u16], second: &[u16], saturation_counts: u16) -> Result<PairStats, CalibrateError> {
    if first.len() != second.len() {
        return Err(CalibrateError::invalid("second", format!("{} samples, the first frame has {}", second.len(), first.len())));
    }
    let n = first.len();
    if n < 2 {
        return Err(CalibrateError::invalid("first", format!("{n} samples: a variance needs at least 2")));
    }
    let (mut sum, mut diff_sum, mut clipped) = (0.0f64, 0.0f64, 0usize);
    for (a, b) in first.iter().zip(second) {
        sum += f64::from(*a) + f64::from(*b);
        diff_sum += f64::from(*a) - f64::from(*b);
        clipped += [a, b].iter().filter(|v| ***v == 0 || ***v >= saturation_counts).count();
    }
    let diff_mean = diff_sum / n as f64;
    let diff_ss: f64 = first.iter().zip(second).map(|(a, b)| (f64::from(*a) - f64::from(*b) - diff_mean).powi(2)).sum();
    Ok(PairStats {
        mean_counts: sum / (2 * n) as f64,
        temporal_variance_counts2: diff_ss / (n - 1) as f64 / 2.0,
        samples: n,
        clipped_fraction: clipped as f64 / (2 * n) as f64,
    })
}

#[derive(Debug, Clone, PartialEq)]
pub struct PhotonTransferConfig {
    /// The ADC's top count (`2^bits − 1`).
    pub saturation_counts: u16,
    /// A level whose mean above the dark is beyond `1 − saturation_margin` of the range
    /// above the dark is left out (EMVA's linear range ends before saturation).
    pub saturation_margin: f64,
    /// A level with more clipped samples than this fraction is left out: clipping
    /// shrinks the variance.
    pub max_clipped_fraction: f64,
    /// The variance rounding adds to each frame, count² (1/12 for a plain ADC).
    pub quantisation_variance_counts2: f64,
}

impl PhotonTransferConfig {
    /// A `bits`-bit camera, 5 % margin, at most 1e-4 clipped, rounding's 1/12.
    pub fn for_bit_depth(bits: u32) -> PhotonTransferConfig {
        PhotonTransferConfig {
            saturation_counts: ((1u32 << bits.clamp(1, 16)) - 1) as u16,
            saturation_margin: 0.05,
            max_clipped_fraction: 1e-4,
            quantisation_variance_counts2: 1.0 / 12.0,
        }
    }

    fn validate(&self) -> Result<(), CalibrateError> {
        if self.saturation_counts == 0 {
            return Err(CalibrateError::invalid("saturation_counts", "must be positive"));
        }
        if !(self.saturation_margin.is_finite() && (0.0..1.0).contains(&self.saturation_margin)) {
            return Err(CalibrateError::invalid("saturation_margin", format!("{}: must lie in [0, 1)", self.saturation_margin)));
        }
        if !(self.max_clipped_fraction.is_finite() && (0.0..1.0).contains(&self.max_clipped_fraction)) {
            return Err(CalibrateError::invalid("max_clipped_fraction", format!("{}: must lie in [0, 1)", self.max_clipped_fraction)));
        }
        if !(self.quantisation_variance_counts2.is_finite() && self.quantisation_variance_counts2 >= 0.0) {
            return Err(CalibrateError::invalid("quantisation_variance_counts2", "must be finite and not negative"));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct PhotonTransferFit {
    /// K, σ_d as the read noise, and as the full well the saturation capacity
    /// `K · (saturation − dark mean)`: the largest signal the camera reports, whether the
    /// well or the ADC ends first (photon transfer cannot tell them apart).
    pub photon_transfer: PhotonTransfer,
    /// The fitted line's value at `μ = 0`: `σ_d²/K² + σ_q²`.
    pub intercept_counts2: f64,
    /// `1/K`.
    pub slope_per_count: f64,
    pub dark_mean_counts: f64,
    /// Indices into `levels` of the levels fitted, and of those left out.
    pub levels_used: Vec<usize>,
    pub levels_excluded: Vec<usize>,
    /// Largest `|measured / fitted − 1|` of the variances fitted (dark included).
    pub max_rel_residual: f64,
}

fn check_stats(input: String, s: &PairStats) -> Result<(), CalibrateError> {
    if !(s.mean_counts.is_finite() && s.temporal_variance_counts2.is_finite() && s.temporal_variance_counts2 >= 0.0 && s.samples >= 2) {
        return Err(CalibrateError::invalid(input, format!("{s:?}: needs a finite mean, a finite variance ≥ 0 and at least 2 samples")));
    }
    Ok(())
}

/// Weighted least squares `y = a + b x`: `(a, b)`.
fn weighted_line(x: &[f64], y: &[f64], w: &[f64]) -> Option<(f64, f64)> {
    let sw: f64 = w.iter().sum();
    let mx = x.iter().zip(w).map(|(x, w)| x * w).sum::<f64>() / sw;
    let my = y.iter().zip(w).map(|(y, w)| y * w).sum::<f64>() / sw;
    let sxx: f64 = x.iter().zip(w).map(|(x, w)| w * (x - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).zip(w).map(|((x, y), w)| w * (x - mx) * (y - my)).sum();
    (sxx > 0.0).then(|| (my - sxy / sxx * mx, sxy / sxx))
}

/// K and the read noise from a dark pair and light pairs (any order), as the module says.
pub fn photon_transfer(dark: &PairStats, levels: &[PairStats], config: &PhotonTransferConfig) -> Result<PhotonTransferFit, CalibrateError> {
    config.validate()?;
    check_stats("dark".into(), dark)?;
    for (i, s) in levels.iter().enumerate() {
        check_stats(format!("levels[{i}]"), s)?;
    }
    if dark.temporal_variance_counts2 < MIN_DARK_VARIANCE_COUNTS2 {
        return Err(CalibrateError::invalid(
            "dark",
            format!("temporal variance {} count² is below {MIN_DARK_VARIANCE_COUNTS2}: rounding's variance then depends on the signal", dark.temporal_variance_counts2),
        ));
    }
    if dark.clipped_fraction > config.max_clipped_fraction {
        return Err(CalibrateError::invalid("dark", format!("{} of its samples clip (at most {} allowed): raise the pedestal", dark.clipped_fraction, config.max_clipped_fraction)));
    }
    let range = f64::from(config.saturation_counts) - dark.mean_counts;
    if range.is_nan() || range <= 0.0 {
        return Err(CalibrateError::invalid("dark", format!("mean {} counts is not below the saturation count {}", dark.mean_counts, config.saturation_counts)));
    }
    let linear = |s: &PairStats| s.mean_counts - dark.mean_counts <= (1.0 - config.saturation_margin) * range && s.clipped_fraction <= config.max_clipped_fraction;
    let (levels_used, levels_excluded): (Vec<usize>, Vec<usize>) = (0..levels.len()).partition(|i| linear(&levels[*i]));
    if levels_used.len() < MIN_LINEAR_LEVELS {
        return Err(CalibrateError::TooFewLevels { found: levels_used.len(), need: MIN_LINEAR_LEVELS });
    }
    let points: Vec<&PairStats> = std::iter::once(dark).chain(levels_used.iter().map(|i| &levels[*i])).collect();
    let x: Vec<f64> = points.iter().map(|s| s.mean_counts - dark.mean_counts).collect();
    let y: Vec<f64> = points.iter().map(|s| s.temporal_variance_counts2).collect();
    let dof: Vec<f64> = points.iter().map(|s| (s.samples - 1) as f64).collect();
    // Start from the measured variances, then weigh by the fitted line's.
    let mut model: Vec<f64> = y.iter().map(|v| v.max(MIN_DARK_VARIANCE_COUNTS2)).collect();
    let mut line = (0.0, 0.0);
    for _ in 0..WEIGHT_ITERATIONS {
        let w: Vec<f64> = model.iter().zip(&dof).map(|(v, n)| n / (2.0 * v * v)).collect();
        line = weighted_line(&x, &y, &w).ok_or(CalibrateError::TooFewLevels { found: 0, need: MIN_LINEAR_LEVELS })?;
        model = x.iter().map(|x| (line.0 + line.1 * x).max(MIN_DARK_VARIANCE_COUNTS2)).collect();
    }
    let (intercept, slope) = line;
    if slope.is_nan() || slope <= 0.0 {
        return Err(CalibrateError::Unphysical { quantity: "slope", reason: format!("{slope} count: the variance does not grow with the signal") });
    }
    let dark_variance = intercept - config.quantisation_variance_counts2;
    if dark_variance < 0.0 {
        return Err(CalibrateError::Unphysical { quantity: "intercept", reason: format!("{intercept} count² is below rounding's {}", config.quantisation_variance_counts2) });
    }
    let k = 1.0 / slope;
    let max_rel_residual = x.iter().zip(&y).map(|(x, y)| (y / (intercept + slope * x) - 1.0).abs()).fold(0.0, f64::max);
    let photon_transfer = PhotonTransfer {
        format_version: PHOTON_TRANSFER_FORMAT_VERSION,
        electrons_per_count: k,
        read_noise_electrons: k * dark_variance.sqrt(),
        full_well_electrons: k * range,
    };
    photon_transfer.validate().map_err(|f| CalibrateError::Unphysical { quantity: "photon transfer", reason: f.to_string() })?;
    Ok(PhotonTransferFit { photon_transfer, intercept_counts2: intercept, slope_per_count: slope, dark_mean_counts: dark.mean_counts, levels_used, levels_excluded, max_rel_residual })
}
