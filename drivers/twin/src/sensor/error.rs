//! What can go wrong when the twin's sensor is asked to do something it cannot do
//! faithfully. Every bad input is an error value, never a panic, so a bench or a dry run
//! can report it and carry on.

/// A refusal by the sensor model, naming the field or the input that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// A model parameter out of its physical range (`field` is the `SensorModel` field).
    #[error("sensor parameter `{field}` = {value}: {reason}")]
    Parameter { field: &'static str, value: f64, reason: String },
    /// The response curve cannot be inverted or evaluated.
    #[error("sensor response: {0}")]
    Response(String),
    /// An image whose pixel count does not match its stated size, or is empty.
    #[error("image of {width}x{height} needs {expected} pixels, found {found}")]
    ImageSize { width: u32, height: u32, expected: usize, found: usize },
    /// A photosite's irradiance is negative, infinite or NaN.
    #[error("irradiance at photosite {index} is {value}; it must be finite and not negative")]
    Irradiance { index: usize, value: f64 },
    #[error("exposure_secs = {0}; it must be finite and not negative")]
    Exposure(f64),
    /// Bayer interpolation needs at least a 2x2 block of photosites.
    #[error("a {width}x{height} image is too small to demosaic (2x2 at least)")]
    TooSmallToDemosaic { width: u32, height: u32 },
    /// An operation that needs a colour filter array was asked of a mono sensor.
    #[error("the sensor has no Bayer pattern")]
    NotBayer,
    /// A noise-check level the model's formula cannot predict (it would clip, or the
    /// response is not linear), which would bias the check rather than test it.
    #[error("noise check at {level_electrons} e: {reason}")]
    NoiseCheckSetup { level_electrons: f64, reason: String },
    /// The operating system refused a worker thread.
    #[error("cannot start a sensor worker thread: {0}")]
    Thread(String),
}
