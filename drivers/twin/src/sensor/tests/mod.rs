//! Tests of the sensor, one file per job, with the few helpers they share.

mod bayer_tests;
mod expose_tests;
mod frame_tests;
mod model_tests;
mod noise_tests;
mod response_tests;

use super::{Image, RawFrame, SensorModel};

/// A flat field of `photons_per_sec` on every photosite.
fn flat(width: u32, height: u32, photons_per_sec: f64) -> Image<f64> {
    Image::filled(width, height, photons_per_sec).expect("a non-empty test image")
}

/// Irradiance that gives `electrons` of photo signal in `exposure_secs` on `model`.
fn photons_for(model: &SensorModel, electrons: f64, exposure_secs: f64) -> f64 {
    electrons / (model.quantum_efficiency * exposure_secs)
}

fn mean(raw: &RawFrame) -> f64 {
    raw.samples.iter().map(|s| *s as f64).sum::<f64>() / raw.samples.len() as f64
}

fn variance(raw: &RawFrame) -> f64 {
    let m = mean(raw);
    raw.samples.iter().map(|s| (*s as f64 - m).powi(2)).sum::<f64>() / (raw.samples.len() as f64 - 1.0)
}
