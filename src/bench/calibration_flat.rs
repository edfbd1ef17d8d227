//! The camera's flat field (issue #6) on the twin's reference sensor: a uniformly lit
//! target seen through a lens that vignettes (the twin's `radial_flat_field`, 20 % down
//! at the corners) with dust on the sensor (a few soft dark spots, which no smooth lens
//! model holds), frames through the sensor's shot, dark and read noise and its ADC,
//! into `vilcap_calibrate::fit_camera_flat_field`; against the true map, both
//! normalised to a mean of 1.

use crate::bench::figure::{Bound, Figure, Kind};
use std::time::Instant;
use vilcap_calibrate::{fit_camera_flat_field, FlatFieldFit, FlatFrames};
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

/// A flat-field measurement: the fit, and the first lit frame as raw counts.
#[derive(Debug, Clone)]
pub struct FlatMeasurement {
    pub fit: FlatFieldFit,
    pub first_lit: Vec<u16>,
}

/// How a flat field is taken: the frame size, the exposure, the light at a pixel with
/// `V = 1`, the frames, and the noise seed (lit frame `k` is seeded `seed + k`, capped
/// frame `k` `seed + 1000 + k`).
#[derive(Debug, Clone, Copy)]
pub struct FlatShots {
    pub width_px: u32,
    pub height_px: u32,
    pub exposure_secs: f64,
    pub electrons_at_unit_gain: f64,
    pub lit_frames: usize,
    pub capped_frames: usize,
    pub seed: u64,
}

/// Lit frames of a uniform target seen through `flat` (the camera's `V(u)`, row-major),
/// capped frames, fitted by `fit_camera_flat_field`. The bench's figure and the
/// wizard's step.
pub fn measure_camera_flat_field(sensor: &SensorModel, flat: &[f64], shots: &FlatShots, threads: usize) -> Result<FlatMeasurement, String> {
    let (w, h) = (shots.width_px, shots.height_px);
    let photons_per_sec = shots.electrons_at_unit_gain / (sensor.quantum_efficiency * shots.exposure_secs);
    let lit_image = Image::new(w, h, flat.iter().map(|v| v * photons_per_sec).collect()).map_err(|e| e.to_string())?;
    let capped_image = Image::filled(w, h, 0.0).map_err(|e| e.to_string())?;
    let expose =
        |image: &Image<f64>, k: u64| sensor.expose(image, shots.exposure_secs, splitmix64(shots.seed.wrapping_add(k)), threads).map(|f| f.samples).map_err(|e| e.to_string());
    let lit: Vec<Vec<u16>> = (0..shots.lit_frames as u64).map(|k| expose(&lit_image, k)).collect::<Result<_, _>>()?;
    let capped: Vec<Vec<u16>> = (0..shots.capped_frames as u64).map(|k| expose(&capped_image, 1000 + k)).collect::<Result<_, _>>()?;
    let lit_refs: Vec<&[u16]> = lit.iter().map(|f| f.as_slice()).collect();
    let capped_refs: Vec<&[u16]> = capped.iter().map(|f| f.as_slice()).collect();
    let fit = fit_camera_flat_field(&FlatFrames { width_px: w, height_px: h, lit: &lit_refs, capped: &capped_refs, saturation_counts: sensor.saturation_counts() })
        .map_err(|e| e.to_string())?;
    let first_lit = lit.into_iter().next().unwrap_or_default();
    Ok(FlatMeasurement { fit, first_lit })
}

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    if !(accuracy || timing) {
        return Ok(Vec::new());
    }
    let started = Instant::now();
    let sensor = SensorModel::reference();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let truth: Vec<f64> = (0..HEIGHT_PX).flat_map(|r| (0..WIDTH_PX).map(move |c| true_flat(c, r))).collect();
    let shots = FlatShots {
        width_px: WIDTH_PX,
        height_px: HEIGHT_PX,
        exposure_secs: EXPOSURE_SECS,
        electrons_at_unit_gain: PEAK_ELECTRONS,
        lit_frames: LIT_FRAMES,
        capped_frames: CAPPED_FRAMES,
        seed: 0xF1A7,
    };
    let fit = measure_camera_flat_field(&sensor, &truth, &shots, threads)?.fit;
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
