//! The noise figure: does the sensor's noise have the size the model says? A flat field
//! at five signal levels is exposed, and the mean and variance of the raw counts (one
//! sample per photosite, before any demosaicing, which would average neighbours and
//! shrink the variance) are compared with the photon-transfer prediction:
//!
//! ```text
//! S            = η Δt X + I_dark Δt                      mean electrons (photo + dark)
//! mean counts  = S / K_eff + pedestal
//! var counts²  = S / K_eff² + σ_read² / K_eff² + 1/12
//! ```
//!
//! The Poisson variance equals its mean; read noise adds in electrons; rounding to whole
//! counts adds 1/12 (Sheppard), exact to better than 1e-8 once the noise spans a count,
//! which every level is checked to do. The relative errors are
//! `|measured − predicted| / predicted` for the variance and, for the mean, the same
//! over the signal above the pedestal (the pedestal is a constant that would hide an
//! error in the signal). At n samples the variance's own standard error is `√(2/n)`:
//! 0.45 % at 10⁵, so the 3 % bound is about seven of them, and a model wrong by more
//! than a few per cent fails.

use super::error::SensorError;
use super::image::Image;
use super::model::SensorModel;
use super::response::Response;
use super::seed::exposure_seed;

/// Signal levels as fractions of the full well: from read-noise dominated to near the
/// top, none clipping (the check refuses a level within 6 σ of a clip).
pub const NOISE_CHECK_FRACTIONS_OF_FULL_WELL: [f64; 5] = [0.01, 0.05, 0.2, 0.5, 0.8];
pub const NOISE_CHECK_EXPOSURE_SECS: f64 = 0.1;
/// The flat field's width; its height is what it takes to reach the sample count.
const FLAT_FIELD_WIDTH_PX: usize = 1024;
/// Margin to any clip, in standard deviations: the chance that one of 10⁶ samples
/// clips is then about 10⁻³, and a clipped one moves the variance by far less than 1 %.
const CLIP_MARGIN_SIGMAS: f64 = 6.0;

#[derive(Debug, Clone, PartialEq)]
pub struct LevelResult {
    /// `S`: the true mean electrons per photosite, photo plus dark.
    pub mean_electrons: f64,
    pub samples: usize,
    pub measured_mean_counts: f64,
    pub predicted_mean_counts: f64,
    pub measured_variance_counts2: f64,
    pub predicted_variance_counts2: f64,
    pub rel_error_mean: f64,
    pub rel_error_variance: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct NoiseCheck {
    pub levels: Vec<LevelResult>,
    /// The worst relative error, mean or variance, over the levels; infinite when the
    /// check could not run (then `failure` says why), so no bound can pass by accident.
    pub max_rel_error: f64,
    pub failure: Option<String>,
}

/// The bench's noise figure on the reference sensor (`SensorModel::reference`), with at
/// least `samples_per_level` photosites per level (2 at least, to have a variance).
pub fn noise_variance_check(samples_per_level: usize, seed: u64) -> NoiseCheck {
    let model = SensorModel::reference();
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    match noise_variance_check_with(&model, &model, samples_per_level, seed, threads) {
        Ok(check) => check,
        Err(e) => NoiseCheck { levels: vec![], max_rel_error: f64::INFINITY, failure: Some(e.to_string()) },
    }
}

/// Expose with `truth`, predict with `prediction`: the same model for the noise figure,
/// a different one to show that the check can fail. Both must have a linear response.
pub fn noise_variance_check_with(
    truth: &SensorModel,
    prediction: &SensorModel,
    samples_per_level: usize,
    seed: u64,
    threads: usize,
) -> Result<NoiseCheck, SensorError> {
    truth.validate()?;
    prediction.validate()?;
    let width = FLAT_FIELD_WIDTH_PX.min(samples_per_level.max(2));
    let height = samples_per_level.max(2).div_ceil(width);
    let dt = NOISE_CHECK_EXPOSURE_SECS;
    let mut levels = Vec::new();
    for (i, fraction) in NOISE_CHECK_FRACTIONS_OF_FULL_WELL.iter().enumerate() {
        let mean_electrons = fraction * truth.full_well_electrons;
        check_level(truth, mean_electrons)?;
        let dark_electrons = truth.dark_current_electrons_per_sec * dt;
        let photons_per_sec = (mean_electrons - dark_electrons).max(0.0) / (truth.quantum_efficiency * dt);
        let flat = Image::filled(width as u32, height as u32, photons_per_sec)?;
        let raw = truth.expose(&flat, dt, exposure_seed(seed, "noise_variance_check", i as u64), threads)?;
        let (measured_mean, measured_variance) = mean_and_variance(&raw.samples);
        let (predicted_mean, predicted_variance) = predict(prediction, photons_per_sec, dt)?;
        let signal = predicted_mean - prediction.pedestal_counts;
        levels.push(LevelResult {
            mean_electrons,
            samples: raw.samples.len(),
            measured_mean_counts: measured_mean,
            predicted_mean_counts: predicted_mean,
            measured_variance_counts2: measured_variance,
            predicted_variance_counts2: predicted_variance,
            rel_error_mean: (measured_mean - predicted_mean).abs() / signal.abs(),
            rel_error_variance: (measured_variance - predicted_variance).abs() / predicted_variance,
        });
    }
    let max_rel_error = levels.iter().map(|l| l.rel_error_mean.max(l.rel_error_variance)).fold(0.0, f64::max);
    Ok(NoiseCheck { levels, max_rel_error, failure: None })
}

/// The model's mean and variance of the counts for irradiance `photons_per_sec`.
fn predict(model: &SensorModel, photons_per_sec: f64, exposure_secs: f64) -> Result<(f64, f64), SensorError> {
    let k = model.effective_electrons_per_count();
    let s = model.quantum_efficiency * exposure_secs * photons_per_sec + model.dark_current_electrons_per_sec * exposure_secs;
    if model.response != Response::Identity {
        return Err(SensorError::NoiseCheckSetup { level_electrons: s, reason: "the prediction needs a linear (identity) response".into() });
    }
    let variance = s / (k * k) + model.read_noise_electrons.powi(2) / (k * k) + 1.0 / 12.0;
    Ok((s / k + model.pedestal_counts, variance))
}

/// Refuse a level the formula cannot describe: one near the full well, the ADC's ends,
/// or with noise under a count (where the 1/12 term is no longer exact).
fn check_level(truth: &SensorModel, mean_electrons: f64) -> Result<(), SensorError> {
    let refuse = |reason: String| Err(SensorError::NoiseCheckSetup { level_electrons: mean_electrons, reason });
    if truth.response != Response::Identity {
        return refuse("the sensor must have a linear (identity) response".into());
    }
    let sigma_electrons = (mean_electrons + truth.read_noise_electrons.powi(2)).sqrt();
    if mean_electrons + CLIP_MARGIN_SIGMAS * sigma_electrons > truth.full_well_electrons {
        return refuse(format!("within {CLIP_MARGIN_SIGMAS} σ of the full well"));
    }
    let k = truth.effective_electrons_per_count();
    let (mean_counts, sigma_counts) = (mean_electrons / k + truth.pedestal_counts, sigma_electrons / k);
    if mean_counts + CLIP_MARGIN_SIGMAS * sigma_counts > truth.saturation_counts() as f64 || mean_counts - CLIP_MARGIN_SIGMAS * sigma_counts < 0.0 {
        return refuse(format!("within {CLIP_MARGIN_SIGMAS} σ of the ADC's range"));
    }
    if sigma_counts < 1.0 {
        return refuse(format!("noise of {sigma_counts:.3} counts is under one count"));
    }
    Ok(())
}

/// Two passes, so the variance does not lose digits to a large mean.
fn mean_and_variance(samples: &[u16]) -> (f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().map(|s| *s as f64).sum::<f64>() / n;
    let ss = samples.iter().map(|s| (*s as f64 - mean).powi(2)).sum::<f64>();
    (mean, ss / (n - 1.0).max(1.0))
}
