//! What a connected camera declares: sensor, ranges, ROI steps, deliverable formats.
//! Read once at configure; requests are checked against it before they reach the
//! device, so a refusal is a typed `OutOfRange` and not a GenICam error string.

use crate::error::AravisError;
use crate::pixel::{self, FormatEntry};
use aravis::prelude::*;
use vilcap_api::{PixelFormat, Roi};

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Capabilities {
    pub sensor: (u32, u32),
    pub exposure_secs: (f64, f64),
    /// `None` when the camera has no gain feature: only 0 dB is then accepted.
    pub gain: Option<(f64, f64)>,
    /// Whether the gain feature is SFNC `Gain` (dB) rather than `GainRaw` (device steps).
    pub gain_is_db: bool,
    /// ROI steps: (x offset, y offset, width, height).
    pub steps: (u32, u32, u32, u32),
    pub formats: Vec<FormatEntry>,
    /// The device's own format names, for refusals.
    pub offered: Vec<String>,
}

impl Capabilities {
    pub fn read(camera: &aravis::Camera, name: &str) -> Result<Self, AravisError> {
        let g = |op: &'static str| move |e: aravis::glib::Error| AravisError::from_glib(name, op, &e);
        let (w, h) = camera.sensor_size().map_err(g("read SensorWidth/SensorHeight"))?;
        let (lo_us, hi_us) = camera.exposure_time_bounds().map_err(g("read exposure bounds"))?;
        let gain = if camera.is_gain_available().unwrap_or(false) {
            Some(camera.gain_bounds().map_err(g("read gain bounds"))?)
        } else {
            None
        };
        let gain_is_db = camera.is_feature_available("Gain").unwrap_or(false);
        // A missing increment node means any step (GenICam's default Inc is 1).
        let step = |r: Result<i32, aravis::glib::Error>| r.ok().filter(|&s| s > 0).unwrap_or(1) as u32;
        let steps = (
            step(camera.x_offset_increment()),
            step(camera.y_offset_increment()),
            step(camera.width_increment()),
            step(camera.height_increment()),
        );
        let codes: Vec<u32> = camera
            .dup_available_pixel_formats()
            .map_err(g("read PixelFormat entries"))?
            .into_iter()
            .map(|v| v as u32)
            .collect();
        let offered = camera
            .dup_available_pixel_formats_as_strings()
            .map(|v| v.into_iter().map(|s| s.to_string()).collect())
            .unwrap_or_else(|_| codes.iter().map(|&c| pixel::pfnc_name(c)).collect());
        if w <= 0 || h <= 0 {
            return Err(AravisError::Refused {
                device: name.into(),
                operation: "read sensor size".into(),
                code: 0,
                message: format!("sensor {w}x{h}"),
            });
        }
        Ok(Capabilities {
            sensor: (w as u32, h as u32),
            exposure_secs: (lo_us / 1e6, hi_us / 1e6),
            gain,
            gain_is_db,
            steps,
            formats: pixel::deliverable(&codes),
            offered,
        })
    }

    pub fn gain_range(&self) -> (f64, f64) {
        self.gain.unwrap_or((0.0, 0.0))
    }

    pub fn vilcap_formats(&self) -> Vec<PixelFormat> {
        pixel::vilcap_formats(&self.formats)
    }

    /// Why an ROI cannot be set, if it cannot: inside the sensor, on the device's steps.
    pub fn check_roi(&self, name: &str, roi: Roi) -> Result<(), AravisError> {
        let (sw, sh) = self.sensor;
        let out = |quantity: &str, requested: u64, min: u32, max: u32| AravisError::OutOfRange {
            device: name.into(),
            quantity: quantity.into(),
            requested: requested as f64,
            min: min as f64,
            max: max as f64,
        };
        if roi.width == 0 || roi.x as u64 + roi.width as u64 > sw as u64 {
            return Err(out("roi x + width", roi.x as u64 + roi.width as u64, 1, sw));
        }
        if roi.height == 0 || roi.y as u64 + roi.height as u64 > sh as u64 {
            return Err(out("roi y + height", roi.y as u64 + roi.height as u64, 1, sh));
        }
        let (sx, sy, swd, sht) = self.steps;
        for (quantity, value, step, max) in [
            ("roi x", roi.x, sx, sw),
            ("roi y", roi.y, sy, sh),
            ("roi width", roi.width, swd, sw),
            ("roi height", roi.height, sht, sh),
        ] {
            if value % step != 0 {
                return Err(out(&format!("{quantity} (a multiple of {step})"), value as u64, 0, max));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps() -> Capabilities {
        Capabilities {
            sensor: (2048, 1536),
            exposure_secs: (1e-5, 10.0),
            gain: None,
            gain_is_db: false,
            steps: (1, 1, 4, 2),
            formats: vec![],
            offered: vec![],
        }
    }

    #[test]
    fn an_roi_must_lie_inside_the_sensor() {
        let c = caps();
        assert!(c.check_roi("cam", Roi { x: 0, y: 0, width: 2048, height: 1536 }).is_ok());
        assert!(c.check_roi("cam", Roi { x: 2048, y: 0, width: 4, height: 2 }).is_err());
        assert!(c.check_roi("cam", Roi { x: 0, y: 1, width: 4, height: 1536 }).is_err());
        assert!(c.check_roi("cam", Roi { x: 0, y: 0, width: 0, height: 2 }).is_err());
        // No overflow on absurd requests.
        assert!(c.check_roi("cam", Roi { x: u32::MAX, y: 0, width: u32::MAX, height: 2 }).is_err());
    }

    #[test]
    fn an_roi_off_the_devices_steps_is_refused_as_a_limit() {
        let err = caps().check_roi("cam", Roi { x: 0, y: 0, width: 6, height: 2 }).unwrap_err();
        let mapped: vilcap_api::DeviceError = err.into();
        assert_eq!(mapped.cause(), "limit");
        assert!(mapped.to_string().contains("multiple of 4"), "{mapped}");
    }

    #[test]
    fn no_gain_feature_means_zero_db_only() {
        assert_eq!(caps().gain_range(), (0.0, 0.0));
    }
}
