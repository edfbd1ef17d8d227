//! A grabbed camera frame and the metadata that makes it usable as a measurement.

use crate::clock::ClockTime;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PixelFormat {
    Mono8,
    Mono16,
    /// Raw Bayer mosaic, RGGB, 16-bit container.
    BayerRggb16,
    Rgb16,
}

impl PixelFormat {
    pub const ALL: [PixelFormat; 4] = [PixelFormat::Mono8, PixelFormat::Mono16, PixelFormat::BayerRggb16, PixelFormat::Rgb16];

    /// The format a rig file or a sequence names by its interface name ([`Self::name`]).
    pub fn from_name(name: &str) -> Option<PixelFormat> {
        PixelFormat::ALL.into_iter().find(|f| f.name() == name)
    }
    pub fn channels(self) -> usize {
        match self {
            PixelFormat::Mono8 | PixelFormat::Mono16 | PixelFormat::BayerRggb16 => 1,
            PixelFormat::Rgb16 => 3,
        }
    }
    pub fn container_bits(self) -> u32 {
        match self {
            PixelFormat::Mono8 => 8,
            _ => 16,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            PixelFormat::Mono8 => "mono8",
            PixelFormat::Mono16 => "mono16",
            PixelFormat::BayerRggb16 => "bayer-rggb16",
            PixelFormat::Rgb16 => "rgb16",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameMeta {
    pub camera: String,
    /// The device's own frame counter for this stream.
    pub sequence_number: u64,
    pub exposure_secs: f64,
    pub gain_db: f64,
    pub pixel_format: PixelFormat,
    /// Significant bits per sample (a 12-bit sensor in a 16-bit container says 12).
    pub bit_depth: u32,
    /// Counts added so that dark pixels are not clipped at zero.
    pub pedestal_counts: f64,
    /// Start of the exposure on the engine's clock.
    pub exposure_start: ClockTime,
    /// The camera's own timestamp, where it has one (seconds, its own epoch).
    pub device_timestamp_secs: Option<f64>,
    /// When the host received the frame, on the engine's clock.
    pub received: ClockTime,
    pub width: u32,
    pub height: u32,
}

/// Samples in row-major order, `channels()` per pixel, as the sensor delivered them.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub meta: FrameMeta,
    pub samples: Vec<u16>,
}

impl Frame {
    pub fn saturation_counts(&self) -> u16 {
        ((1u32 << self.meta.bit_depth) - 1) as u16
    }
}
