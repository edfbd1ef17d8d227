//! The camera's flat field `V(u)`: frames of a uniformly lit target (a diffuser over
//! the lens, an integrating sphere) and capped frames at the same exposure, averaged
//! pixel by pixel, the dark mean subtracted, and normalised to a mean of 1. Pixel by
//! pixel, with no smooth model: a flat field also holds what no lens model has (dust,
//! the sensor's per-pixel response), and averaging enough frames brings its noise under
//! what the capture needs — the result says how far (`noise_rel_rms`, from the frames'
//! own scatter).

use crate::error::CalibrateError;
use vilcap_scene::calibration::FlatField;

/// Frames of one size, as raw counts.
#[derive(Debug, Clone, Copy)]
pub struct FlatFrames<'a> {
    pub width_px: u32,
    pub height_px: u32,
    pub lit: &'a [&'a [u16]],
    pub capped: &'a [&'a [u16]],
    /// A count at or above this is saturated (the camera's `saturation_counts`).
    pub saturation_counts: u16,
}

#[derive(Debug, Clone, PartialEq)]
pub struct FlatFieldFit {
    pub flat_field: FlatField,
    /// The mean signal above the dark, counts per frame.
    pub mean_signal_counts: f64,
    /// The map's own noise, relative RMS over pixels: each pixel's standard error from
    /// the scatter of its lit frames, over the mean.
    pub noise_rel_rms: f64,
}

/// Frames a flat field needs at the least: two lit (for the scatter), one capped.
pub const MIN_LIT_FRAMES: usize = 2;

pub fn fit_camera_flat_field(frames: &FlatFrames) -> Result<FlatFieldFit, CalibrateError> {
    let n = frames.width_px as usize * frames.height_px as usize;
    if n == 0 {
        return Err(CalibrateError::invalid("width_px", "an empty frame"));
    }
    if frames.lit.len() < MIN_LIT_FRAMES || frames.capped.is_empty() {
        return Err(CalibrateError::TooFewSamples { input: "flat-field frames (lit, capped)".into(), found: frames.lit.len().min(frames.capped.len()), need: MIN_LIT_FRAMES });
    }
    for (what, list) in [("lit", frames.lit), ("capped", frames.capped)] {
        if let Some(k) = list.iter().position(|f| f.len() != n) {
            return Err(CalibrateError::invalid("frames", format!("{what} frame {k} has {} samples; {} × {} needs {n}", list[k].len(), frames.width_px, frames.height_px)));
        }
    }
    let mut dark = vec![0.0f64; n];
    for f in frames.capped {
        for (d, z) in dark.iter_mut().zip(f.iter()) {
            *d += f64::from(*z);
        }
    }
    dark.iter_mut().for_each(|d| *d /= frames.capped.len() as f64);
    let (mut sum, mut sum2) = (vec![0.0f64; n], vec![0.0f64; n]);
    for (k, f) in frames.lit.iter().enumerate() {
        // A saturated pixel's value is a floor, not a measurement: the exposure was too long.
        if let Some(i) = f.iter().position(|z| *z >= frames.saturation_counts) {
            return Err(CalibrateError::invalid("frames", format!("lit frame {k} saturates at pixel ({}, {}): shorten the exposure", i % frames.width_px as usize, i / frames.width_px as usize)));
        }
        for i in 0..n {
            let z = f64::from(f[i]) - dark[i];
            sum[i] += z;
            sum2[i] += z * z;
        }
    }
    let m = frames.lit.len() as f64;
    let mean: Vec<f64> = sum.iter().map(|s| s / m).collect();
    let overall = mean.iter().sum::<f64>() / n as f64;
    if !(overall > 0.0) {
        return Err(CalibrateError::Unphysical { quantity: "flat field", reason: format!("the lit frames are no brighter than the capped ones (mean {overall:.3} counts above dark)") });
    }
    // Standard error of each pixel's mean, from its own scatter across the lit frames.
    let noise2: f64 = (0..n).map(|i| ((sum2[i] / m - mean[i] * mean[i]).max(0.0) * m / (m - 1.0)) / m).sum::<f64>() / n as f64;
    let gain: Vec<f32> = mean.iter().map(|v| (v.max(0.0) / overall) as f32).collect();
    Ok(FlatFieldFit { flat_field: FlatField::new(frames.width_px, frames.height_px, gain), mean_signal_counts: overall, noise_rel_rms: noise2.sqrt() / overall })
}
