//! A tiny camera simulator, independent of the crate's variance formulas: per frame,
//! electrons `Poisson(Δt(Σ W̃ r + b + dark)) + N(0, σ_read²)`, counts `round(e/K)`,
//! linearised rate `(K·z − dark·Δt)/Δt`, and `H = Σ_j w_j · rate_j` over all frames
//! (black frames included, with their negative weights).

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal, Poisson};

use vilcap_multiplex::{Design, HdrTarget, NoiseModel, PixelSample, Prediction};

/// Mean and variance of simulated `H` at one sample.
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    pub mean: f64,
    pub variance: f64,
    pub trials: usize,
}

impl Measured {
    /// Standard error of the variance estimate (near-Gaussian `H`): `var·√(2/(n−1))`.
    pub fn variance_standard_error(&self) -> f64 {
        self.variance * (2.0 / (self.trials as f64 - 1.0)).sqrt()
    }
}

/// The true `H = Σ_u c_u r_u` at a sample.
pub fn true_h(target: &HdrTarget, sample: &PixelSample) -> f64 {
    target
        .coefficients()
        .iter()
        .zip(&sample.component_rates_e_per_s)
        .map(|(c, r)| c * r)
        .sum()
}

pub fn simulate(
    design: &Design,
    prediction: &Prediction,
    target: &HdrTarget,
    noise: &NoiseModel,
    sample: &PixelSample,
    trials: usize,
    seed: u64,
) -> Measured {
    let space = target.space();
    let read = Normal::new(0.0, noise.read_noise_e).expect("read noise is finite");
    let frames: Vec<(f64, f64, Option<Poisson<f64>>)> = design
        .frames
        .iter()
        .enumerate()
        .map(|(j, frame)| {
            let exposure = prediction.exposures_secs[j];
            let light: f64 = frame
                .level_of_region
                .iter()
                .enumerate()
                .filter_map(|(region, level)| level.and_then(|level| space.index(region, level)))
                .map(|u| sample.component_rates_e_per_s[u])
                .sum::<f64>()
                + sample.black_rate_e_per_s;
            let mean_electrons = exposure * (light + noise.dark_current_e_per_s);
            assert!(
                mean_electrons <= noise.full_well_e * noise.full_well_fill_fraction * (1.0 + 1e-12),
                "frame {j} would saturate"
            );
            let photons = (mean_electrons > 0.0)
                .then(|| Poisson::new(mean_electrons).expect("positive mean"));
            (exposure, prediction.weights[j], photons)
        })
        .collect();
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut sum, mut sum_sq) = (0.0, 0.0);
    let k = noise.electrons_per_count;
    for _ in 0..trials {
        let mut h = 0.0;
        for (exposure, weight, photons) in &frames {
            let collected = photons.as_ref().map_or(0.0, |p| p.sample(&mut rng));
            let electrons = (collected + read.sample(&mut rng)).min(noise.full_well_e);
            let counts = (electrons / k).round();
            let rate = (k * counts - noise.dark_current_e_per_s * exposure) / exposure;
            h += weight * rate;
        }
        sum += h;
        sum_sq += h * h;
    }
    let n = trials as f64;
    let mean = sum / n;
    Measured {
        mean,
        variance: (sum_sq - n * mean * mean) / (n - 1.0),
        trials,
    }
}

/// Mean over the samples of the simulated variance (what the chooser ranks by). Equal
/// samples are simulated once and counted as many times as they occur.
pub fn simulate_pooled(
    design: &Design,
    prediction: &Prediction,
    target: &HdrTarget,
    noise: &NoiseModel,
    samples: &[PixelSample],
    trials: usize,
    seed: u64,
) -> (f64, f64) {
    let mut distinct: Vec<(&PixelSample, usize)> = Vec::new();
    for s in samples {
        match distinct.iter_mut().find(|(d, _)| *d == s) {
            Some((_, count)) => *count += 1,
            None => distinct.push((s, 1)),
        }
    }
    let measured: Vec<(Measured, f64)> = distinct
        .iter()
        .enumerate()
        .map(|(p, (s, count))| {
            let m = simulate(
                design,
                prediction,
                target,
                noise,
                s,
                trials,
                seed.wrapping_add(p as u64 * 7919),
            );
            (m, *count as f64)
        })
        .collect();
    let n = samples.len() as f64;
    let pooled = measured
        .iter()
        .map(|(m, count)| count * m.variance)
        .sum::<f64>()
        / n;
    let standard_error = measured
        .iter()
        .map(|(m, count)| (count * m.variance_standard_error()).powi(2))
        .sum::<f64>()
        .sqrt()
        / n;
    (pooled, standard_error)
}
