//! One capture of the pose image at a pose cache: every frame rendered once, exposed on
//! the twin's reference sensor per camera channel, linearised to rates and weighted
//! into `H`; the noise-free `H₀` from the frames' exact mean rates; the predicted
//! `σ_H²` per sample; all against the rig-ideal image (mod.rs states the formulas).

use vilcap_twin::rig::{DriveFrame, PoseCache, PreparedRig, RigImage};
use vilcap_twin::sensor::{exposure_seed, Image, SensorModel};

use super::{FULL_WELL_FILL, KAPPA_E_PER_S, MAX_EXPOSURE_SECS, MIN_IDEAL_OF_MEAN, SEED};

/// One frame of the capture (`copies` exposures of it): its weight and rendered radiance.
struct Shown {
    weight: f64,
    copies: usize,
    image: RigImage,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judged {
    /// `√(Σ (H − I)² / Σ σ_H²)`.
    pub error_over_noise: f64,
    /// `√(Σ (H₀ − I)² / Σ I²)`.
    pub bias_rel: f64,
    /// `√(Σ (H₀ − I)² / Σ σ_H²)`: the deterministic error in units of the noise.
    pub bias_over_noise: f64,
}

/// (pixel, channel) pairs that see the object and are well above zero in the ideal.
pub fn compared_samples(ideal: &RigImage) -> Vec<(usize, usize)> {
    let on: Vec<usize> = (0..ideal.object_mask.len()).filter(|&i| ideal.object_mask[i]).collect();
    let mut out = Vec::new();
    for ch in 0..3 {
        let mean = on.iter().map(|&i| ideal.radiance_rel[i][ch]).sum::<f64>() / on.len().max(1) as f64;
        out.extend(on.iter().filter(|&&i| ideal.radiance_rel[i][ch] > MIN_IDEAL_OF_MEAN * mean).map(|&i| (i, ch)));
    }
    out
}

/// `drives`: (weight `10^L`, frame) per level shown; `black_frames` black exposures
/// share the weight `−Σ 10^L`.
pub fn capture(
    rig: &PreparedRig,
    cache: &PoseCache<'_>,
    drives: &[(f64, DriveFrame)],
    black_frames: usize,
    ideal: &RigImage,
    samples: &[(usize, usize)],
    site: &str,
) -> Result<Judged, String> {
    let render = |frame: &DriveFrame| rig.screen_radiance(frame).and_then(|s| cache.render_frame(&s)).map_err(|e| e.to_string());
    let mut frames = Vec::new();
    for (weight, drive) in drives {
        frames.push(Shown { weight: *weight, copies: 1, image: render(drive)? });
    }
    let sum_w: f64 = drives.iter().map(|d| d.0).sum();
    frames.push(Shown { weight: -sum_w / black_frames as f64, copies: black_frames, image: render(&DriveFrame::Uniform([0.0; 3]))? });
    let sensor = SensorModel::reference();
    let k = sensor.effective_electrons_per_count();
    let full_well = sensor.full_well_electrons.min((f64::from(sensor.saturation_counts()) - sensor.pedestal_counts) * k);
    let dark = sensor.dark_current_electrons_per_sec;
    let per_frame_var = sensor.read_noise_electrons.powi(2) + k * k / 12.0;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (width, height) = (ideal.width_px, ideal.height_px);
    let n = (width * height) as usize;
    // Per channel of every camera pixel: H, the noise-free H₀ and the predicted σ_H².
    let mut h = vec![[0.0f64; 3]; n];
    let mut h0 = vec![[0.0f64; 3]; n];
    let mut var = vec![[0.0f64; 3]; n];
    let mut compared = vec![[false; 3]; n];
    for &(i, ch) in samples {
        compared[i][ch] = true;
    }
    let mut exposure_index = 0u64;
    let mut saturated = 0usize;
    for frame in &frames {
        // Light is not negative: the coarse cut's first-order terms can dip a dark pixel.
        let x = |i: usize, ch: usize| frame.image.radiance_rel[i][ch].max(0.0);
        // The longest exposure that keeps the brightest compared sample's mean charge
        // at FULL_WELL_FILL of the full well (the ADC's top, for this sensor).
        let brightest = samples.iter().map(|&(i, ch)| x(i, ch)).fold(0.0, f64::max);
        let exposure = MAX_EXPOSURE_SECS.min(FULL_WELL_FILL * full_well / (KAPPA_E_PER_S * brightest + dark).max(1e-300));
        let copies = frame.copies as f64;
        for &(i, ch) in samples {
            h0[i][ch] += copies * frame.weight * x(i, ch);
            let e = KAPPA_E_PER_S * x(i, ch) * exposure + dark * exposure + per_frame_var;
            var[i][ch] += copies * frame.weight * frame.weight * e / (KAPPA_E_PER_S * exposure).powi(2);
        }
        for _ in 0..frame.copies {
            for ch in 0..3 {
                let photons = (0..n).map(|i| KAPPA_E_PER_S * x(i, ch) / sensor.quantum_efficiency).collect();
                let irradiance = Image::new(width, height, photons).map_err(|e| e.to_string())?;
                let raw = sensor.expose(&irradiance, exposure, exposure_seed(SEED, site, exposure_index), threads).map_err(|e| e.to_string())?;
                exposure_index += 1;
                // a = K (z − pedestal) / Δt electrons/s; H in radiance units: w a / κ.
                let scale = frame.weight * k / (exposure * KAPPA_E_PER_S);
                for (i, &z) in raw.samples.iter().enumerate() {
                    h[i][ch] += scale * (f64::from(z) - sensor.pedestal_counts);
                    saturated += usize::from(raw.saturated[i] && compared[i][ch]);
                }
            }
        }
    }
    if saturated > 0 {
        return Err(format!("{site}: {saturated} compared photosites saturated; the exposures were to prevent that"));
    }
    let (mut err2, mut var_sum, mut bias2, mut ideal2) = (0.0, 0.0, 0.0, 0.0);
    for &(i, ch) in samples {
        let want = ideal.radiance_rel[i][ch];
        err2 += (h[i][ch] - want).powi(2);
        var_sum += var[i][ch];
        bias2 += (h0[i][ch] - want).powi(2);
        ideal2 += want * want;
    }
    Ok(Judged { error_over_noise: (err2 / var_sum).sqrt(), bias_rel: (bias2 / ideal2).sqrt(), bias_over_noise: (bias2 / var_sum).sqrt() })
}
