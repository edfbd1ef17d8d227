//! A raw exposure as the API's `Frame`, with the metadata that makes it a measurement:
//! the format follows the sensor (mono or RGGB mosaic, never demosaiced), and bit depth,
//! pedestal, exposure and gain are the model's true values.

use super::error::SensorError;
use super::expose::RawFrame;
use super::image::Image;
use super::model::SensorModel;
use vilcap_api::{ClockTime, Frame, FrameMeta, PixelFormat};

/// What the sensor cannot know about a frame: who took it and when.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameStamp {
    pub camera: String,
    pub sequence_number: u64,
    pub exposure_start: ClockTime,
    pub received: ClockTime,
    pub device_timestamp_secs: Option<f64>,
}

impl SensorModel {
    pub fn pixel_format(&self) -> PixelFormat {
        match self.bayer {
            Some(_) => PixelFormat::BayerRggb16,
            None => PixelFormat::Mono16,
        }
    }

    /// The frame a camera with this sensor would deliver for `raw`.
    pub fn to_frame(&self, raw: &RawFrame, stamp: FrameStamp) -> Result<Frame, SensorError> {
        let expected = raw.width as usize * raw.height as usize;
        if expected == 0 || raw.samples.len() != expected {
            return Err(SensorError::ImageSize { width: raw.width, height: raw.height, expected, found: raw.samples.len() });
        }
        Ok(Frame {
            meta: FrameMeta {
                camera: stamp.camera,
                sequence_number: stamp.sequence_number,
                exposure_secs: raw.exposure_secs,
                gain_db: self.gain_db,
                pixel_format: self.pixel_format(),
                bit_depth: self.bit_depth,
                pedestal_counts: self.pedestal_counts,
                exposure_start: stamp.exposure_start,
                device_timestamp_secs: stamp.device_timestamp_secs,
                received: stamp.received,
                width: raw.width,
                height: raw.height,
            },
            samples: raw.samples.clone(),
        })
    }
}

impl RawFrame {
    /// The counts as a plane of `f64`, e.g. to demosaic for a preview.
    pub fn to_image(&self) -> Result<Image<f64>, SensorError> {
        Image::new(self.width, self.height, self.samples.iter().map(|s| *s as f64).collect())
    }
}
