//! Cameras: settings, streaming, frames with their metadata.

use crate::error::DeviceResult;
use crate::frame::{Frame, PixelFormat};
use crate::lifecycle::Lifecycle;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Roi {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraSettings {
    pub exposure_secs: f64,
    pub gain_db: f64,
    pub pixel_format: PixelFormat,
    pub roi: Roi,
}

pub trait CameraRead {
    fn settings(&self) -> CameraSettings;
    fn sensor_size(&self) -> (u32, u32);
    fn exposure_range_secs(&self) -> (f64, f64);
    fn gain_range_db(&self) -> (f64, f64);
    fn pixel_formats(&self) -> Vec<PixelFormat>;
    fn is_streaming(&self) -> bool;
    /// Whether the link answers (a cheap query; suspenders poll it).
    fn check_link(&self) -> DeviceResult<()> {
        Ok(())
    }
}

pub trait Camera: CameraRead + Lifecycle {
    fn set_exposure_secs(&mut self, exposure_secs: f64) -> DeviceResult<()>;
    fn set_gain_db(&mut self, gain_db: f64) -> DeviceResult<()>;
    fn set_pixel_format(&mut self, format: PixelFormat) -> DeviceResult<()>;
    fn set_roi(&mut self, roi: Roi) -> DeviceResult<()>;
    fn start_stream(&mut self) -> DeviceResult<()>;
    fn stop_stream(&mut self) -> DeviceResult<()>;
    /// Expose and deliver one frame. `timeout_secs` is a real-time safety bound.
    fn grab(&mut self, timeout_secs: f64) -> DeviceResult<Frame>;
}

impl<T: CameraRead + ?Sized> CameraRead for Box<T> {
    fn settings(&self) -> CameraSettings {
        (**self).settings()
    }
    fn sensor_size(&self) -> (u32, u32) {
        (**self).sensor_size()
    }
    fn exposure_range_secs(&self) -> (f64, f64) {
        (**self).exposure_range_secs()
    }
    fn gain_range_db(&self) -> (f64, f64) {
        (**self).gain_range_db()
    }
    fn pixel_formats(&self) -> Vec<PixelFormat> {
        (**self).pixel_formats()
    }
    fn is_streaming(&self) -> bool {
        (**self).is_streaming()
    }
    fn check_link(&self) -> DeviceResult<()> {
        (**self).check_link()
    }
}

impl<T: Camera + ?Sized> Camera for Box<T> {
    fn set_exposure_secs(&mut self, exposure_secs: f64) -> DeviceResult<()> {
        (**self).set_exposure_secs(exposure_secs)
    }
    fn set_gain_db(&mut self, gain_db: f64) -> DeviceResult<()> {
        (**self).set_gain_db(gain_db)
    }
    fn set_pixel_format(&mut self, format: PixelFormat) -> DeviceResult<()> {
        (**self).set_pixel_format(format)
    }
    fn set_roi(&mut self, roi: Roi) -> DeviceResult<()> {
        (**self).set_roi(roi)
    }
    fn start_stream(&mut self) -> DeviceResult<()> {
        (**self).start_stream()
    }
    fn stop_stream(&mut self) -> DeviceResult<()> {
        (**self).stop_stream()
    }
    fn grab(&mut self, timeout_secs: f64) -> DeviceResult<Frame> {
        (**self).grab(timeout_secs)
    }
}
