//! `AravisCamera`: a GenICam camera (GigE Vision or USB3 Vision) behind vilcap's
//! camera contract, through libaravis.
//!
//! Settings are checked against what the camera declared at configure and then read
//! back, so `settings()` and the frames' metadata say what the device really uses.
//! The ROI and the pixel format change the payload and are refused while streaming.

use crate::capabilities::Capabilities;
use crate::config::AravisConfig;
use crate::error::AravisError;
use crate::pixel::FormatEntry;
use crate::stream::{Acquisition, StreamStatistics};
use crate::system::{self, Identity};
use aravis::prelude::*;
use std::sync::Arc;
use vilcap_api::{
    Camera, CameraRead, CameraSettings, Clock, DeviceInfo, DeviceResult, Frame, FrameMeta, Lifecycle, PixelFormat, Roi,
};

pub struct AravisCamera {
    config: AravisConfig,
    clock: Arc<dyn Clock>,
    link: Option<Link>,
    /// Who the camera was, kept after finalize for provenance.
    identity: Option<Identity>,
    settings: CameraSettings,
    acquisition: Option<Acquisition>,
    /// The last stream's counts, kept after it stops.
    last_statistics: Option<StreamStatistics>,
}

/// What exists while connected.
struct Link {
    camera: aravis::Camera,
    caps: Capabilities,
    /// The device format behind `settings.pixel_format`.
    format: FormatEntry,
}

/// A value read back after a write: the request itself when they differ only by the
/// rounding of a unit conversion (seconds ↔ µs), the device's value when it really
/// changed it (a quantised exposure, an integer gain).
pub(crate) fn settle(requested: f64, read_back: f64) -> f64 {
    if (read_back - requested).abs() <= 1e-9 * requested.abs().max(1e-300) {
        requested
    } else {
        read_back
    }
}

/// Seconds as the µs GenICam's exposure takes, without the conversion's float noise:
/// 4e-5 s is 40 µs, not 39.99999999999999 µs, which a device with an integer µs
/// register (the fake camera) would truncate to 39.
pub(crate) fn secs_to_us(secs: f64) -> f64 {
    ((secs * 1e6) * 1e6).round() / 1e6
}

fn limit(name: &str, quantity: &str, requested: f64, (min, max): (f64, f64)) -> Result<(), AravisError> {
    if requested.is_finite() && requested >= min && requested <= max {
        Ok(())
    } else {
        Err(AravisError::OutOfRange { device: name.into(), quantity: quantity.into(), requested, min, max })
    }
}

impl AravisCamera {
    /// A camera to be opened at configure; nothing is contacted yet.
    pub fn new(config: AravisConfig, clock: Arc<dyn Clock>) -> Self {
        AravisCamera {
            config,
            clock,
            link: None,
            identity: None,
            settings: CameraSettings {
                exposure_secs: 0.0,
                gain_db: 0.0,
                pixel_format: PixelFormat::Mono8,
                roi: Roi { x: 0, y: 0, width: 0, height: 0 },
            },
            acquisition: None,
            last_statistics: None,
        }
    }

    pub fn config(&self) -> &AravisConfig {
        &self.config
    }

    /// Who the camera is (vendor, model, serial, device id, firmware), once it has
    /// been connected; still known after finalize.
    pub fn identity(&self) -> Option<&Identity> {
        self.identity.as_ref()
    }

    /// Whether `gain_db` is the SFNC `Gain` in dB (true) or the device's raw gain
    /// steps (`GainRaw`, false: the fake camera and some older cameras).
    pub fn gain_is_db(&self) -> bool {
        self.link.as_ref().is_some_and(|l| l.caps.gain_is_db)
    }

    /// The running stream's counts, or the last one's after it stopped.
    pub fn stream_statistics(&self) -> Option<StreamStatistics> {
        self.acquisition.as_ref().map(|a| a.statistics()).or(self.last_statistics)
    }

    fn name(&self) -> &str {
        &self.config.name
    }

    fn link(&self, operation: &str) -> Result<&Link, AravisError> {
        self.link.as_ref().ok_or_else(|| AravisError::WrongState {
            device: self.config.name.clone(),
            operation: operation.into(),
            state: "not configured".into(),
        })
    }

    fn idle_link(&self, operation: &str) -> Result<&Link, AravisError> {
        if self.acquisition.is_some() {
            return Err(AravisError::WrongState {
                device: self.config.name.clone(),
                operation: operation.into(),
                state: "streaming (the payload size must not change)".into(),
            });
        }
        self.link(operation)
    }

    fn glib(&self, operation: &str, e: aravis::glib::Error) -> AravisError {
        AravisError::from_glib(self.name(), operation, &e)
    }

    fn connect(&mut self) -> Result<(), AravisError> {
        let name = self.config.name.clone();
        let camera = system::open(&name, self.config.device.as_deref())?;
        let g = |op: &'static str| {
            let name = name.clone();
            move |e: aravis::glib::Error| AravisError::from_glib(&name, op, &e)
        };
        // A camera left acquiring (a crashed run) would refuse the ROI and format.
        let _ = camera.stop_acquisition();
        // The engine sets exposure and gain itself; automatic control would overrule it.
        if camera.is_exposure_auto_available().unwrap_or(false) {
            camera.set_exposure_time_auto(aravis::Auto::Off).map_err(g("set ExposureAuto Off"))?;
        }
        if camera.is_gain_auto_available().unwrap_or(false) {
            camera.set_gain_auto(aravis::Auto::Off).map_err(g("set GainAuto Off"))?;
        }
        let caps = Capabilities::read(&camera, &name)?;
        let current = camera.pixel_format().map_err(g("read PixelFormat"))?.raw();
        let format = match caps.formats.iter().find(|e| e.pfnc == current).or(caps.formats.first()) {
            Some(&entry) => entry,
            None => {
                return Err(AravisError::UnsupportedPixelFormat {
                    device: name,
                    format: "any deliverable format".into(),
                    offered: caps.offered.join(", "),
                })
            }
        };
        if format.pfnc != current {
            camera.set_pixel_format(aravis::PixelFormat::from_raw(format.pfnc)).map_err(g("set PixelFormat"))?;
        }
        let exposure_secs = camera.exposure_time().map_err(g("read exposure"))? / 1e6;
        let gain_db = if caps.gain.is_some() { camera.gain().map_err(g("read gain"))? } else { 0.0 };
        let (x, y, w, h) = camera.region().map_err(g("read region"))?;
        self.settings = CameraSettings {
            exposure_secs,
            gain_db,
            pixel_format: format.format,
            roi: Roi { x: x.max(0) as u32, y: y.max(0) as u32, width: w.max(0) as u32, height: h.max(0) as u32 },
        };
        self.identity = Some(system::identity(&camera));
        self.link = Some(Link { camera, caps, format });
        Ok(())
    }

    fn stop(&mut self) -> Result<(), AravisError> {
        match (self.acquisition.take(), self.link.as_ref()) {
            (Some(acq), Some(link)) => {
                self.last_statistics = Some(acq.statistics());
                acq.stop(&link.camera, &self.config.name)
            }
            _ => Ok(()),
        }
    }

    /// `Camera::grab` with this driver's own error: tells an incomplete frame
    /// (`IncompleteFrame`) from a timeout or a malformed one without parsing text.
    pub fn grab_typed(&mut self, timeout_secs: f64) -> Result<Frame, AravisError> {
        let name = self.config.name.clone();
        let Some(acq) = self.acquisition.as_mut() else {
            return Err(AravisError::WrongState {
                device: name,
                operation: "grab".into(),
                state: "not streaming".into(),
            });
        };
        let Some(link) = self.link.as_ref() else {
            return Err(AravisError::WrongState {
                device: name,
                operation: "grab".into(),
                state: "not configured".into(),
            });
        };
        let clock = self.clock.clone();
        let mut exposure_start = clock.now();
        let raw = acq.grab(&link.camera, &name, timeout_secs, || exposure_start = clock.now())?;
        let received = clock.now();
        Ok(Frame {
            meta: FrameMeta {
                camera: name,
                sequence_number: raw.frame_id,
                exposure_secs: self.settings.exposure_secs,
                gain_db: self.settings.gain_db,
                pixel_format: raw.entry.format,
                bit_depth: raw.entry.bit_depth,
                pedestal_counts: self.config.pedestal_counts,
                exposure_start,
                device_timestamp_secs: (raw.device_timestamp_ns != 0).then_some(raw.device_timestamp_ns as f64 / 1e9),
                received,
                width: raw.width,
                height: raw.height,
            },
            samples: raw.samples,
        })
    }
}

impl Drop for AravisCamera {
    fn drop(&mut self) {
        // Leave no camera acquiring behind a dropped driver; nothing to report to.
        let _ = self.stop();
    }
}

impl Lifecycle for AravisCamera {
    fn info(&self) -> DeviceInfo {
        let unknown = || "unknown (not connected)".to_string();
        match self.identity() {
            Some(id) => DeviceInfo {
                name: self.config.name.clone(),
                driver: "aravis".into(),
                model: format!("{} {}", id.vendor, id.model).trim().to_string(),
                serial: id.serial.clone(),
                firmware: id.firmware.clone(),
            },
            None => DeviceInfo {
                name: self.config.name.clone(),
                driver: "aravis".into(),
                model: unknown(),
                serial: self.config.device.clone().unwrap_or_else(unknown),
                firmware: unknown(),
            },
        }
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        if self.link.is_none() {
            self.connect()?;
        }
        Ok(())
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        // A camera emits no light and moves nothing: activation only needs the link.
        self.link("activate")?;
        Ok(())
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        Ok(self.stop()?)
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        let stopped = self.stop();
        // Dropping the camera closes the control channel, releasing the device.
        self.link = None;
        Ok(stopped?)
    }
}

impl CameraRead for AravisCamera {
    fn settings(&self) -> CameraSettings {
        self.settings.clone()
    }
    fn sensor_size(&self) -> (u32, u32) {
        self.link.as_ref().map(|l| l.caps.sensor).unwrap_or((0, 0))
    }
    fn exposure_range_secs(&self) -> (f64, f64) {
        self.link.as_ref().map(|l| l.caps.exposure_secs).unwrap_or((0.0, 0.0))
    }
    fn gain_range_db(&self) -> (f64, f64) {
        self.link.as_ref().map(|l| l.caps.gain_range()).unwrap_or((0.0, 0.0))
    }
    fn pixel_formats(&self) -> Vec<PixelFormat> {
        self.link.as_ref().map(|l| l.caps.vilcap_formats()).unwrap_or_default()
    }
    fn is_streaming(&self) -> bool {
        self.acquisition.is_some()
    }
    fn check_link(&self) -> DeviceResult<()> {
        let link = self.link("check link")?;
        // A register read that must cross the link (Aravis caches no registers by default).
        link.camera.sensor_size().map_err(|e| self.glib("check link", e))?;
        Ok(())
    }
}

impl Camera for AravisCamera {
    fn set_exposure_secs(&mut self, exposure_secs: f64) -> DeviceResult<()> {
        let link = self.link("set exposure")?;
        limit(self.name(), "exposure_secs", exposure_secs, link.caps.exposure_secs)?;
        link.camera.set_exposure_time(secs_to_us(exposure_secs)).map_err(|e| self.glib("set exposure", e))?;
        let read_us = link.camera.exposure_time().map_err(|e| self.glib("read exposure", e))?;
        self.settings.exposure_secs = settle(exposure_secs, read_us / 1e6);
        Ok(())
    }
    fn set_gain_db(&mut self, gain_db: f64) -> DeviceResult<()> {
        let link = self.link("set gain")?;
        limit(self.name(), "gain_db", gain_db, link.caps.gain_range())?;
        if link.caps.gain.is_none() {
            // No gain feature: 0 dB, the only value in range, is what the camera does.
            return Ok(());
        }
        link.camera.set_gain(gain_db).map_err(|e| self.glib("set gain", e))?;
        let read = link.camera.gain().map_err(|e| self.glib("read gain", e))?;
        self.settings.gain_db = settle(gain_db, read);
        Ok(())
    }
    fn set_pixel_format(&mut self, format: PixelFormat) -> DeviceResult<()> {
        let link = self.idle_link("set pixel format")?;
        let Some(entry) = crate::pixel::choose(&link.caps.formats, format) else {
            return Err(AravisError::UnsupportedPixelFormat {
                device: self.config.name.clone(),
                format: format.name().into(),
                offered: link.caps.offered.join(", "),
            }
            .into());
        };
        link.camera
            .set_pixel_format(aravis::PixelFormat::from_raw(entry.pfnc))
            .map_err(|e| self.glib("set PixelFormat", e))?;
        let read = link.camera.pixel_format().map_err(|e| self.glib("read PixelFormat", e))?.raw();
        if read != entry.pfnc {
            return Err(AravisError::Refused {
                device: self.config.name.clone(),
                operation: "set PixelFormat".into(),
                code: 0,
                message: format!("asked for {}, the device uses {}", entry.genicam_name, crate::pixel::pfnc_name(read)),
            }
            .into());
        }
        self.settings.pixel_format = entry.format;
        if let Some(l) = self.link.as_mut() {
            l.format = entry;
        }
        Ok(())
    }
    fn set_roi(&mut self, roi: Roi) -> DeviceResult<()> {
        let link = self.idle_link("set roi")?;
        link.caps.check_roi(self.name(), roi)?;
        let as_i32 = |v: u32| v as i32; // checked inside the sensor, so it fits
        link.camera
            .set_region(as_i32(roi.x), as_i32(roi.y), as_i32(roi.width), as_i32(roi.height))
            .map_err(|e| self.glib("set region", e))?;
        let (x, y, w, h) = link.camera.region().map_err(|e| self.glib("read region", e))?;
        let read = Roi { x: x.max(0) as u32, y: y.max(0) as u32, width: w.max(0) as u32, height: h.max(0) as u32 };
        self.settings.roi = read;
        if read != roi {
            return Err(AravisError::Refused {
                device: self.config.name.clone(),
                operation: "set region".into(),
                code: 0,
                message: format!("asked for {roi:?}, the device uses {read:?}"),
            }
            .into());
        }
        Ok(())
    }
    fn start_stream(&mut self) -> DeviceResult<()> {
        if self.acquisition.is_some() {
            return Ok(());
        }
        let link = self.link("start stream")?;
        // The priming frame's exposure, its transfer, and a margin for a loaded host.
        let prime_bound = self.settings.exposure_secs + 2.0;
        self.acquisition = Some(Acquisition::start(&link.camera, &self.config, prime_bound)?);
        Ok(())
    }
    fn stop_stream(&mut self) -> DeviceResult<()> {
        Ok(self.stop()?)
    }
    fn grab(&mut self, timeout_secs: f64) -> DeviceResult<Frame> {
        Ok(self.grab_typed(timeout_secs)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_api::WallClock;

    #[test]
    fn seconds_become_whole_microseconds_when_they_are_meant_to() {
        assert_eq!(secs_to_us(1e-5 * 4.0), 40.0);
        assert_eq!(secs_to_us(0.02), 20_000.0);
        assert_eq!(secs_to_us(1.5e-7), 0.15);
    }

    #[test]
    fn settle_keeps_the_request_through_unit_rounding_but_not_through_quantisation() {
        let requested = 4e-5;
        assert_eq!(settle(requested, (requested * 1e6) * 1e-6), requested);
        assert_eq!(settle(0.010, 0.009_984), 0.009_984);
        assert_eq!(settle(2.5, 2.0), 2.0);
        assert_eq!(settle(0.0, 0.0), 0.0);
    }

    #[test]
    fn before_configure_every_command_is_a_wrong_state_and_nothing_is_contacted() {
        let mut cam = AravisCamera::new(AravisConfig::new("cam", Some("192.0.2.1".into())), Arc::new(WallClock::new()));
        for e in [
            cam.set_exposure_secs(0.01).unwrap_err(),
            cam.set_roi(Roi { x: 0, y: 0, width: 2, height: 2 }).unwrap_err(),
            cam.start_stream().unwrap_err(),
            cam.grab(0.1).unwrap_err(),
            cam.check_link().unwrap_err(),
        ] {
            assert_eq!(e.cause(), "wrong-state", "{e}");
        }
        assert!(!cam.is_streaming());
        assert_eq!(cam.sensor_size(), (0, 0));
        assert_eq!(cam.info().serial, "192.0.2.1");
    }
}
