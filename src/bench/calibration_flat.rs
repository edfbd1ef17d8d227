//! The camera's flat field (issue #6) on the twin's reference sensor: a uniformly lit
//! target seen through a lens that vignettes (the twin's `radial_flat_field`, 20 % down
//! at the corners) with dust on the sensor (a few soft dark spots, which no smooth lens
//! model holds), frames through the sensor's shot, dark and read noise and its ADC,
//! into `vilcap_calibrate::fit_camera_flat_field`; against the true map, both
//! normalised to a mean of 1.

use crate::bench::figure::{Bound, Figure, Kind};
use std::time::Instant;
use vilcap_calibrate::{fit_camera_flat_field, FlatFrames};
use vilcap_twin::hash::splitmix64;
use vilcap_twin::sensor::{radial_flat_field, Image, SensorModel};

const WIDTH_PX: u32 = 1024;
const HEIGHT_PX: u32 = 768;
const EXPOSURE_SECS: f64 = 1e-3;
/// Electrons at the brightest pixel: well inside the reference sensor's range.
const PEAK_ELECTRONS: f64 = 7000.0;
const LIT_FRAMES: usize = 16;
const CAPPED_FRAMES: usize = 8;
const VIGNETTING_AT_CORNER: f64 = 0.2;
/// Dust: (x, y, radius px, depth).
const DUST: [(f64, f64, f64, f64); 4] = [(200.0, 150.0, 6.0, 0.08), (700.0, 420.0, 10.0, 0.05), (880.0, 90.0, 4.0, 0.12), (333.0, 600.0, 8.0, 0.06)];

fn true_flat(col: u32, row: u32) -> f64 {
    let dust: f64 = DUST.iter().map(|(x, y, r, d)| d * (-((col as f64 - x).powi(2) + (row as f64 - y).powi(2)) / (r * r)).exp()).sum();
    radial_flat_field(VIGNETTING_AT_CORNER, WIDTH_PX, HEIGHT_PX, col, row) * (1.0 - dust)
}

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    if !(accuracy || timing) {
        return Ok(Vec::new());
    }
    let started = Instant::now();
    let sensor = SensorModel::reference();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let truth: Vec<f64> = (0..HEIGHT_PX).flat_map(|r| (0..WIDTH_PX).map(move |c| true_flat(c, r))).collect();
    let photons_per_sec = PEAK_ELECTRONS / (sensor.quantum_efficiency * EXPOSURE_SECS);
    let lit_image = Image::new(WIDTH_PX, HEIGHT_PX, truth.iter().map(|v| v * photons_per_sec).collect()).map_err(|e| e.to_string())?;
    let capped_image = Image::filled(WIDTH_PX, HEIGHT_PX, 0.0).map_err(|e| e.to_string())?;
    let expose = |image: &Image<f64>, k: u64| sensor.expose(image, EXPOSURE_SECS, splitmix64(0xF1A7 + k), threads).map(|f| f.samples).map_err(|e| e.to_string());
    let lit: Vec<Vec<u16>> = (0..LIT_FRAMES as u64).map(|k| expose(&lit_image, k)).collect::<Result<_, _>>()?;
    let capped: Vec<Vec<u16>> = (0..CAPPED_FRAMES as u64).map(|k| expose(&capped_image, 1000 + k)).collect::<Result<_, _>>()?;
    let lit_refs: Vec<&[u16]> = lit.iter().map(|f| f.as_slice()).collect();
    let capped_refs: Vec<&[u16]> = capped.iter().map(|f| f.as_slice()).collect();
    let fit = fit_camera_flat_field(&FlatFrames { width_px: WIDTH_PX, height_px: HEIGHT_PX, lit: &lit_refs, capped: &capped_refs, saturation_counts: sensor.saturation_counts() })
        .map_err(|e| e.to_string())?;
    let estimate = &fit.flat_field.map.image.channels[0].1;
    let truth_mean = truth.iter().sum::<f64>() / truth.len() as f64;
    let rms = (estimate.iter().zip(&truth).map(|(e, t)| (*e as f64 - t / truth_mean).powi(2)).sum::<f64>() / truth.len() as f64).sqrt();
    let secs = started.elapsed().as_secs_f64();
    let mut out = Vec::new();
    if accuracy {
        let a = Kind::Accuracy;
        out.push(Figure::new("camera_flat_field_rel_error", rms, "ratio", Bound::AtMost(0.01), a));
        out.push(Figure::new("camera_flat_field_noise_rel", fit.noise_rel_rms, "ratio", Bound::Reported, a));
        out.push(Figure::new("camera_flat_field_frames", LIT_FRAMES as f64, "frames", Bound::Reported, a));
    }
    if timing {
        out.push(Figure::new("camera_flat_field_secs", secs, "s", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}
