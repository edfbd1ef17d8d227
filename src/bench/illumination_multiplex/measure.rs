//! var(H) measured on the twin's sensor: every frame of a design exposed `trials`
//! times with independent seeds (Poisson photon and dark noise, read noise, full well,
//! pedestal, 12-bit quantisation: `vilcap_twin::sensor`, not the multiplexing crate's
//! own noise formulas), each frame linearised as a capture does it,
//! `z = (K (counts − pedestal) − I_dark Δt) / Δt`, and `H = Σ_j w_j z_j`. The variance
//! of `H` over the trials at each pixel, pooled (mean) over the pixels, is what the
//! prediction's `var_h_pooled` states.

use vilcap_multiplex::{Design, Prediction};
use vilcap_twin::sensor::{exposure_seed, Image, SensorModel};

use super::regimes::Regime;

/// The pooled pixels are exposed as one compact image of this width (photosites are
/// independent, so where a pixel sits in the image changes nothing but its seed).
const PACKED_WIDTH_PX: usize = 256;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Mean over the pixels of the per-pixel variance of `H` over the trials.
    pub var_h_pooled: f64,
    /// The pooled variance's own sampling error, relative: `√(Σ_p 2 v_p² / (T − 1)) /
    /// Σ_p v_p` with `v_p` the predicted variances (H near Gaussian).
    pub rel_standard_error: f64,
    /// Photosites that hit the full well or the ADC's top in frames with a weight.
    pub saturated_photosites: usize,
}

/// How many pixels are measured: the largest multiple of the packed width in the pool.
pub fn measured_pixel_count(samples: usize) -> usize {
    samples / PACKED_WIDTH_PX * PACKED_WIDTH_PX
}

/// Photons/s on each measured pixel in frame `j`: `(Σ_u W̃_ju r_u + b) / η`.
fn frame_irradiance(regime: &Regime, design: &Design, j: usize, pixels: usize, quantum_efficiency: f64) -> Result<Image<f64>, String> {
    let space = regime.target.space();
    let lit: Vec<usize> = design.frames[j]
        .level_of_region
        .iter()
        .enumerate()
        .filter_map(|(region, level)| level.and_then(|level| space.index(region, level)))
        .collect();
    let photons = regime.samples[..pixels]
        .iter()
        .map(|s| (lit.iter().map(|&u| s.component_rates_e_per_s[u]).sum::<f64>() + s.black_rate_e_per_s) / quantum_efficiency)
        .collect();
    Image::new(PACKED_WIDTH_PX as u32, (pixels / PACKED_WIDTH_PX) as u32, photons).map_err(|e| e.to_string())
}

pub fn measure(regime: &Regime, design: &Design, prediction: &Prediction, sensor: &SensorModel, trials: usize, seed: u64, site: &str) -> Result<Measured, String> {
    let pixels = measured_pixel_count(regime.samples.len());
    if pixels == 0 || trials < 2 {
        return Err(format!("var(H) needs pixels and at least two trials ({pixels} pixels, {trials} trials)"));
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let k = sensor.effective_electrons_per_count();
    let dark_e_per_s = sensor.dark_current_electrons_per_sec;
    // Only frames with a weight count (a zero-weight frame is not in H at all).
    let frames: Vec<(usize, Image<f64>)> = (0..design.frames.len())
        .filter(|&j| prediction.weights[j] != 0.0)
        .map(|j| frame_irradiance(regime, design, j, pixels, sensor.quantum_efficiency).map(|image| (j, image)))
        .collect::<Result<_, _>>()?;
    // Welford's running mean and sum of squared deviations per pixel.
    let mut mean = vec![0.0f64; pixels];
    let mut m2 = vec![0.0f64; pixels];
    let mut h = vec![0.0f64; pixels];
    let mut saturated_photosites = 0;
    for trial in 0..trials {
        h.iter_mut().for_each(|x| *x = 0.0);
        for (j, irradiance) in &frames {
            let exposure_secs = prediction.exposures_secs[*j];
            let frame_seed = exposure_seed(seed, site, (trial * design.frames.len() + j) as u64);
            let raw = sensor.expose(irradiance, exposure_secs, frame_seed, threads).map_err(|e| e.to_string())?;
            saturated_photosites += raw.saturated_count();
            let weight = prediction.weights[*j];
            let dark_e = dark_e_per_s * exposure_secs;
            let scale = weight / exposure_secs;
            for (acc, &counts) in h.iter_mut().zip(&raw.samples) {
                *acc += scale * (k * (f64::from(counts) - sensor.pedestal_counts) - dark_e);
            }
        }
        let n = (trial + 1) as f64;
        for ((m, s), &x) in mean.iter_mut().zip(m2.iter_mut()).zip(&h) {
            let delta = x - *m;
            *m += delta / n;
            *s += delta * (x - *m);
        }
    }
    let var_h_pooled = m2.iter().sum::<f64>() / (trials as f64 - 1.0) / pixels as f64;
    let predicted = &prediction.var_h_per_sample[..pixels];
    let sum: f64 = predicted.iter().sum();
    let sum_sq: f64 = predicted.iter().map(|v| v * v).sum();
    let rel_standard_error = (2.0 * sum_sq / (trials as f64 - 1.0)).sqrt() / sum;
    Ok(Measured { var_h_pooled, rel_standard_error, saturated_photosites })
}
