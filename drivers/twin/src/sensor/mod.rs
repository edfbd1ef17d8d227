//! The twin's camera sensor: light on a photosite → electrons → counts, exactly as
//! `image-formation.md` ("What a camera sees") states it, so a capture on the twin can
//! be judged against the true calibration the model also reports.
//!
//! - `model`: `SensorModel`, its validation and its true calibration (photon transfer,
//!   dark model, response) in `vilcap_scene::calibration` types.
//! - `expose`: irradiance → `RawFrame`, with Poisson, dark and read noise, full well,
//!   pedestal, response and quantisation; deterministic per seed and thread count.
//! - `seed`: per-exposure seeds (as the plain simulator derives them) and per-block
//!   generators.
//! - `bayer`: the RGGB mosaic and a bilinear demosaic for previews.
//! - `frame`: a `RawFrame` as the API's `Frame`.
//! - `noise_check`: the noise figure the bench runs (measured vs predicted mean and
//!   variance at five levels).

mod bayer;
mod error;
mod expose;
mod frame;
mod image;
mod model;
mod noise_check;
mod response;
mod seed;
mod vignetting;

#[cfg(test)]
mod tests;

pub use bayer::{BayerPattern, BLUE, GREEN, RED};
pub use error::SensorError;
pub use expose::{RawFrame, ROWS_PER_BLOCK};
pub use frame::FrameStamp;
pub use image::Image;
pub use model::SensorModel;
pub use noise_check::{
    noise_variance_check, noise_variance_check_with, LevelResult, NoiseCheck, NOISE_CHECK_EXPOSURE_SECS, NOISE_CHECK_FRACTIONS_OF_FULL_WELL,
};
pub use response::Response;
pub use seed::{block_rng, exposure_seed};
pub use vignetting::radial_flat_field;

/// RGGB mosaic of an RGB irradiance image (see `BayerPattern::mosaic`).
pub fn mosaic(rgb_irradiance: &Image<[f64; 3]>) -> Result<Image<f64>, SensorError> {
    BayerPattern::Rggb.mosaic(rgb_irradiance)
}

/// Bilinear RGGB demosaic of raw photosites (see `BayerPattern::demosaic_bilinear`).
pub fn demosaic_bilinear(raw: &Image<f64>) -> Result<Image<[f64; 3]>, SensorError> {
    BayerPattern::Rggb.demosaic_bilinear(raw)
}
