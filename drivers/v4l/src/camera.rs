//! `V4lCamera`: a V4L2 capture device behind vilcap's camera contract.
//!
//! Settings are checked against what the device declared at configure (formats,
//! frame sizes, control ranges) and then read back, so `settings()` and the frames'
//! metadata say what the device really uses. V4L2 has no general ROI: the ROI is the
//! frame size, at the origin, and must be one the device lists for the format. The ROI
//! and the pixel format change the payload and are refused while streaming.

use crate::config::V4lConfig;
use crate::controls::{self, Controls, CID_EXPOSURE_ABSOLUTE, CID_EXPOSURE_AUTO, CID_GAIN, EXPOSURE_MANUAL};
use crate::enumerate::{self, NodeInfo};
use crate::error::{ioctl, shielded, V4lError};
use crate::formats::{self, DeviceFormat, FormatEntry};
use crate::stream::{Acquisition, GrabRequest, Layout};
use std::sync::Arc;
use v4l::video::Capture;
use vilcap_api::{
    Camera, CameraRead, CameraSettings, Clock, DeviceInfo, DeviceResult, Frame, FrameMeta, Lifecycle, PixelFormat, Roi,
};

pub struct V4lCamera {
    config: V4lConfig,
    clock: Arc<dyn Clock>,
    link: Option<Link>,
    /// What the node said it was, kept after finalize for provenance.
    info: Option<NodeInfo>,
    settings: CameraSettings,
    acquisition: Option<Acquisition>,
}

/// What exists while the device is open.
struct Link {
    device: v4l::Device,
    formats: Vec<DeviceFormat>,
    controls: Controls,
    /// The device format behind `settings.pixel_format`, and its negotiated layout.
    entry: FormatEntry,
    layout: Layout,
    /// The largest frame the device lists for any deliverable format.
    sensor: (u32, u32),
    /// One frame period (`VIDIOC_G_PARM`), bounding the readout; 0 when unknown.
    frame_period_secs: f64,
}

/// A value read back after a write: the request itself when they differ only by the
/// rounding of a unit conversion, the device's value when it really changed it.
pub(crate) fn settle(requested: f64, read_back: f64) -> f64 {
    if (read_back - requested).abs() <= 1e-9 * requested.abs().max(1e-300) {
        requested
    } else {
        read_back
    }
}

/// Whether `roi` can be delivered by a device listing `format`'s sizes within
/// `sensor`: at the origin, and a listed size.
pub(crate) fn check_roi(name: &str, roi: Roi, sensor: (u32, u32), format: &DeviceFormat) -> Result<(), V4lError> {
    let outside = |quantity: &str, requested: u32, max: u32| V4lError::OutOfRange {
        device: name.into(),
        quantity: quantity.into(),
        requested: requested as f64,
        min: 0.0,
        max: max as f64,
    };
    if roi.x >= sensor.0 || roi.x.saturating_add(roi.width) > sensor.0 {
        return Err(outside("roi x + width", roi.x.saturating_add(roi.width), sensor.0));
    }
    if roi.y >= sensor.1 || roi.y.saturating_add(roi.height) > sensor.1 {
        return Err(outside("roi y + height", roi.y.saturating_add(roi.height), sensor.1));
    }
    let refuse = |reason: String| V4lError::RoiNotOffered {
        device: name.into(),
        x: roi.x,
        y: roi.y,
        width: roi.width,
        height: roi.height,
        reason,
    };
    if roi.x != 0 || roi.y != 0 {
        return Err(refuse("V4L2 has no general ROI; this driver sets only the frame size, at the origin".into()));
    }
    if !format.offers(roi.width, roi.height) {
        let sizes: Vec<String> = format
            .sizes
            .iter()
            .map(|s| match s {
                formats::FrameSizes::Discrete { width, height } => format!("{width}x{height}"),
                formats::FrameSizes::Stepwise { min, max, step } => {
                    format!("{}x{} to {}x{} in steps of {}x{}", min.0, min.1, max.0, max.1, step.0, step.1)
                }
            })
            .collect();
        return Err(refuse(format!(
            "{} lists only these frame sizes: {}",
            formats::fourcc_name(format.fourcc),
            if sizes.is_empty() { "none".into() } else { sizes.join(", ") }
        )));
    }
    Ok(())
}

impl V4lCamera {
    /// A camera to be opened at configure; nothing is touched yet.
    pub fn new(config: V4lConfig, clock: Arc<dyn Clock>) -> Self {
        V4lCamera {
            config,
            clock,
            link: None,
            info: None,
            settings: CameraSettings {
                exposure_secs: 0.0,
                gain_db: 0.0,
                pixel_format: PixelFormat::Mono8,
                roi: Roi { x: 0, y: 0, width: 0, height: 0 },
            },
            acquisition: None,
        }
    }

    pub fn config(&self) -> &V4lConfig {
        &self.config
    }

    /// What the node said it was (driver, card, bus), once opened; kept after finalize.
    pub fn node_info(&self) -> Option<&NodeInfo> {
        self.info.as_ref()
    }

    /// The formats the device lists, with how this driver takes each (once opened).
    pub fn device_formats(&self) -> Vec<DeviceFormat> {
        self.link.as_ref().map(|l| l.formats.clone()).unwrap_or_default()
    }

    /// The V4L2 format behind the current pixel format (once opened).
    pub fn device_format(&self) -> Option<FormatEntry> {
        self.link.as_ref().map(|l| l.entry)
    }

    /// Buffers the kernel granted to the running stream (it may give more than asked).
    pub fn stream_buffers(&self) -> Option<usize> {
        self.acquisition.as_ref().map(Acquisition::buffers)
    }

    fn name(&self) -> &str {
        &self.config.name
    }

    fn wrong_state(&self, operation: &str, state: &str) -> V4lError {
        V4lError::WrongState { device: self.config.name.clone(), operation: operation.into(), state: state.into() }
    }

    fn link(&self, operation: &str) -> Result<&Link, V4lError> {
        self.link.as_ref().ok_or_else(|| self.wrong_state(operation, "not configured"))
    }

    fn idle_link(&self, operation: &str) -> Result<&Link, V4lError> {
        if self.acquisition.is_some() {
            return Err(self.wrong_state(operation, "streaming (the payload size must not change)"));
        }
        self.link(operation)
    }

    /// Set format and size, and check the device took them.
    fn apply_format(&self, device: &v4l::Device, entry: FormatEntry, width: u32, height: u32) -> Result<Layout, V4lError> {
        let name = self.name();
        let wanted = v4l::Format::new(width, height, v4l::FourCC::new(&entry.fourcc));
        let got = ioctl(name, "VIDIOC_S_FMT", || device.set_format(&wanted))?;
        if got.fourcc.repr != entry.fourcc || (got.width, got.height) != (width, height) {
            return Err(V4lError::Refused {
                device: name.into(),
                operation: "VIDIOC_S_FMT".into(),
                errno: 0,
                message: format!(
                    "asked for {} {width}x{height}, the device uses {} {}x{}",
                    entry.fourcc_name(),
                    formats::fourcc_name(got.fourcc.repr),
                    got.width,
                    got.height
                ),
            });
        }
        Ok(Layout { fourcc: entry.fourcc, width, height, bytes_per_line: got.stride })
    }

    fn connect(&mut self) -> Result<(), V4lError> {
        self.config.validate()?;
        let name = self.config.name.clone();
        let path = self.config.device.clone();
        let (device, info) = shielded(&name, "open", || enumerate::identify(&path, &name))??;
        if let Some(reason) = &info.unusable {
            return Err(V4lError::NotACaptureDevice { device: name, path: path.display().to_string(), reason: reason.clone() });
        }
        self.info = Some(info);
        let device_formats = formats::query(&device, &name)?;
        let deliverable: Vec<(FormatEntry, DeviceFormat)> =
            formats::deliverable(&device_formats).into_iter().map(|(e, f)| (e, f.clone())).collect();
        let current = ioctl(&name, "VIDIOC_G_FMT", || device.format()).ok();
        // A device that lists no frame sizes has at least the one it is set to.
        let sensor = deliverable
            .iter()
            .filter_map(|(_, f)| f.largest())
            .max_by_key(|&(w, h)| w as u64 * h as u64)
            .or(current.map(|c| (c.width, c.height)))
            .unwrap_or((0, 0));
        let Some((first, _)) = deliverable.first() else {
            return Err(V4lError::UnsupportedPixelFormat {
                device: name,
                format: "any measurement format".into(),
                offered: formats::offered(&device_formats),
            });
        };
        let ranges = controls::query(&device, &name)?;
        let controls = Controls::from_ranges(&name, &ranges)?;
        // The engine sets exposure itself; automatic exposure would overrule it.
        if controls.exposure_auto.is_some() {
            controls::write(&device, &name, CID_EXPOSURE_AUTO, "V4L2_CID_EXPOSURE_AUTO (manual)", EXPOSURE_MANUAL)?;
        }
        // Keep the device's current format and size where this driver can take them.
        let (entry, width, height) = match current.and_then(|c| {
            deliverable
                .iter()
                .find(|(e, f)| e.fourcc == c.fourcc.repr && (f.sizes.is_empty() || f.offers(c.width, c.height)))
                .map(|(e, _)| (*e, c.width, c.height))
        }) {
            Some(kept) => kept,
            None => {
                let (w, h) = deliverable[0].1.largest().unwrap_or(sensor);
                (*first, w, h)
            }
        };
        let layout = self.apply_format(&device, entry, width, height)?;
        let exposure_units =
            controls::read(&device, &name, CID_EXPOSURE_ABSOLUTE, "V4L2_CID_EXPOSURE_ABSOLUTE")?;
        let gain_db = match (&controls.gain, self.config.gain) {
            (Some(_), Some(scale)) => scale.units_to_db(controls::read(&device, &name, CID_GAIN, "V4L2_CID_GAIN")?),
            _ => 0.0,
        };
        let frame_period_secs = ioctl(&name, "VIDIOC_G_PARM", || device.params())
            .ok()
            .map(|p| p.interval)
            .filter(|i| i.denominator > 0)
            .map(|i| i.numerator as f64 / i.denominator as f64)
            .unwrap_or(0.0);
        self.settings = CameraSettings {
            exposure_secs: controls::exposure_units_to_secs(exposure_units),
            gain_db,
            pixel_format: entry.format,
            roi: Roi { x: 0, y: 0, width, height },
        };
        self.link = Some(Link { device, formats: device_formats, controls, entry, layout, sensor, frame_period_secs });
        Ok(())
    }

    fn stop(&mut self) -> Result<(), V4lError> {
        match self.acquisition.take() {
            Some(acq) => acq.stop(&self.config.name),
            None => Ok(()),
        }
    }

    /// A setting changed: frames already exposing carry the old one.
    fn changed(&mut self) {
        let settle = self.config.settle_frames;
        if let Some(acq) = self.acquisition.as_mut() {
            acq.settle_pending = settle;
        }
    }

    /// `Camera::grab` with this driver's own error: tells a lost or corrupt frame from
    /// a timeout or a malformed one without parsing text.
    pub fn grab_typed(&mut self, timeout_secs: f64) -> Result<Frame, V4lError> {
        let name = self.config.name.clone();
        let Some(link) = self.link.as_ref() else { return Err(self.wrong_state("grab", "not configured")) };
        let Some(acq) = self.acquisition.as_mut() else {
            return Err(V4lError::WrongState { device: name, operation: "grab".into(), state: "not streaming".into() });
        };
        let request = GrabRequest {
            timeout_secs,
            exposure_secs: self.settings.exposure_secs,
            readout_bound_secs: link.frame_period_secs,
            layout: link.layout,
        };
        let asked = self.clock.now();
        let result = acq.grab(&name, &request);
        if !acq.is_alive() {
            self.acquisition = None;
        }
        let grabbed = result?;
        let received = self.clock.now();
        // The exposure's start on the engine's clock: the request's engine time plus how
        // long after the request (on CLOCK_MONOTONIC) the exposure can have begun.
        let after_request_secs = match grabbed.earliest_start_mono_secs {
            Some(start) => start - grabbed.request_mono_secs,
            // No timestamp: the latest start consistent with the frame's arrival.
            None => received.secs_since(asked) - self.settings.exposure_secs - link.frame_period_secs,
        };
        let exposure_start = asked.plus_secs(after_request_secs).min(received);
        let s = grabbed.samples;
        Ok(Frame {
            meta: FrameMeta {
                camera: name,
                sequence_number: grabbed.sequence,
                exposure_secs: self.settings.exposure_secs,
                gain_db: self.settings.gain_db,
                pixel_format: s.format,
                bit_depth: s.bit_depth,
                pedestal_counts: self.config.pedestal_counts,
                exposure_start,
                device_timestamp_secs: grabbed.stamp.secs(),
                received,
                width: s.width,
                height: s.height,
            },
            samples: s.samples,
        })
    }
}

impl std::fmt::Debug for V4lCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("V4lCamera")
            .field("name", &self.config.name)
            .field("device", &self.config.device)
            .field("configured", &self.link.is_some())
            .field("streaming", &self.acquisition.is_some())
            .field("settings", &self.settings)
            .finish()
    }
}

impl Drop for V4lCamera {
    fn drop(&mut self) {
        // Leave no device streaming behind a dropped driver; nothing to report to.
        let _ = self.stop();
        if let Some(link) = self.link.take() {
            let _ = shielded(&self.config.name, "close", move || drop(link));
        }
    }
}

impl Lifecycle for V4lCamera {
    fn info(&self) -> DeviceInfo {
        let path = self.config.device.display().to_string();
        match &self.info {
            Some(info) => DeviceInfo {
                name: self.config.name.clone(),
                driver: format!("v4l2 ({})", info.driver),
                model: info.card.clone(),
                serial: format!("{path} @ {}", info.bus),
                firmware: format!("{}.{}.{}", info.version.0, info.version.1, info.version.2),
            },
            None => DeviceInfo {
                name: self.config.name.clone(),
                driver: "v4l2".into(),
                model: "unknown (not opened)".into(),
                serial: path,
                firmware: "unknown (not opened)".into(),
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
        if let Some(link) = self.link.take() {
            // Closing the node releases the device; the v4l crate panics if close fails.
            shielded(&self.config.name, "close", move || drop(link))?;
        }
        Ok(stopped?)
    }
}

impl CameraRead for V4lCamera {
    fn settings(&self) -> CameraSettings {
        self.settings.clone()
    }
    fn sensor_size(&self) -> (u32, u32) {
        self.link.as_ref().map(|l| l.sensor).unwrap_or((0, 0))
    }
    fn exposure_range_secs(&self) -> (f64, f64) {
        self.link.as_ref().map(|l| l.controls.exposure_range_secs()).unwrap_or((0.0, 0.0))
    }
    fn gain_range_db(&self) -> (f64, f64) {
        self.link.as_ref().map(|l| l.controls.gain_range_db(self.config.gain)).unwrap_or((0.0, 0.0))
    }
    fn pixel_formats(&self) -> Vec<PixelFormat> {
        self.link.as_ref().map(|l| formats::vilcap_formats(&l.formats)).unwrap_or_default()
    }
    fn is_streaming(&self) -> bool {
        self.acquisition.is_some()
    }
    fn check_link(&self) -> DeviceResult<()> {
        let link = self.link("check link")?;
        // A cheap ioctl the kernel answers from the device's driver: fails once it is gone.
        ioctl(self.name(), "VIDIOC_QUERYCAP", || link.device.query_caps())?;
        Ok(())
    }
}

impl Camera for V4lCamera {
    fn set_exposure_secs(&mut self, exposure_secs: f64) -> DeviceResult<()> {
        let link = self.link("set exposure")?;
        let units = link.controls.exposure_units_for(self.name(), exposure_secs)?;
        let read =
            controls::write(&link.device, self.name(), CID_EXPOSURE_ABSOLUTE, "V4L2_CID_EXPOSURE_ABSOLUTE", units)?;
        self.settings.exposure_secs = settle(exposure_secs, controls::exposure_units_to_secs(read));
        self.changed();
        Ok(())
    }
    fn set_gain_db(&mut self, gain_db: f64) -> DeviceResult<()> {
        let link = self.link("set gain")?;
        let Some(units) = link.controls.gain_units_for(self.name(), gain_db, self.config.gain)? else {
            // 0 dB of an uncalibrated or gainless device: the gain as it is.
            return Ok(());
        };
        let read = controls::write(&link.device, self.name(), CID_GAIN, "V4L2_CID_GAIN", units)?;
        let scale = self.config.gain.ok_or_else(|| self.wrong_state("set gain", "without a gain scale"))?;
        self.settings.gain_db = settle(gain_db, scale.units_to_db(read));
        self.changed();
        Ok(())
    }
    fn set_pixel_format(&mut self, format: PixelFormat) -> DeviceResult<()> {
        let link = self.idle_link("set pixel format")?;
        let candidates = formats::deliverable(&link.formats);
        let roi = self.settings.roi;
        // The best device format for `format`, at the present size if it lists it.
        let choice = candidates
            .iter()
            .filter(|(e, _)| e.format == format)
            .find(|(_, f)| f.offers(roi.width, roi.height))
            .or_else(|| candidates.iter().find(|(e, _)| e.format == format));
        let Some((entry, device_format)) = choice else {
            return Err(V4lError::UnsupportedPixelFormat {
                device: self.config.name.clone(),
                format: format.name().into(),
                offered: formats::offered(&link.formats),
            }
            .into());
        };
        let (width, height) = if device_format.offers(roi.width, roi.height) {
            (roi.width, roi.height)
        } else {
            device_format.largest().unwrap_or(link.sensor)
        };
        let entry = *entry;
        let layout = self.apply_format(&link.device, entry, width, height)?;
        self.settings.pixel_format = entry.format;
        self.settings.roi = Roi { x: 0, y: 0, width, height };
        if let Some(l) = self.link.as_mut() {
            l.entry = entry;
            l.layout = layout;
        }
        Ok(())
    }
    fn set_roi(&mut self, roi: Roi) -> DeviceResult<()> {
        let link = self.idle_link("set roi")?;
        let Some(format) = link.formats.iter().find(|f| f.fourcc == link.entry.fourcc) else {
            return Err(self.wrong_state("set roi", "the current format is not listed by the device").into());
        };
        check_roi(self.name(), roi, link.sensor, format)?;
        let layout = self.apply_format(&link.device, link.entry, roi.width, roi.height)?;
        self.settings.roi = roi;
        if let Some(l) = self.link.as_mut() {
            l.layout = layout;
        }
        Ok(())
    }
    fn start_stream(&mut self) -> DeviceResult<()> {
        if self.acquisition.is_some() {
            return Ok(());
        }
        let link = self.link("start stream")?;
        let c = &self.config;
        self.acquisition = Some(Acquisition::start(&link.device, &c.name, c.buffer_count, c.settle_frames)?);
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
    use crate::formats::{classify, FrameSizes};
    use vilcap_api::WallClock;

    fn grey(sizes: Vec<FrameSizes>) -> DeviceFormat {
        DeviceFormat { fourcc: *b"GREY", description: "8-bit Greyscale".into(), sizes, taken: classify(*b"GREY") }
    }

    #[test]
    fn settle_keeps_the_request_through_unit_rounding_but_not_through_quantisation() {
        assert_eq!(settle(0.0004, 4.0 / 1e4), 0.0004);
        assert_eq!(settle(0.010, 0.0099), 0.0099);
        assert_eq!(settle(0.0, 0.0), 0.0);
    }

    #[test]
    fn the_roi_is_a_listed_frame_size_at_the_origin() {
        let f = grey(vec![FrameSizes::Discrete { width: 640, height: 480 }, FrameSizes::Discrete { width: 320, height: 240 }]);
        let sensor = (640, 480);
        check_roi("cam", Roi { x: 0, y: 0, width: 320, height: 240 }, sensor, &f).unwrap();
        check_roi("cam", Roi { x: 0, y: 0, width: 640, height: 480 }, sensor, &f).unwrap();
        match check_roi("cam", Roi { x: 0, y: 0, width: 300, height: 200 }, sensor, &f) {
            Err(V4lError::RoiNotOffered { reason, .. }) => assert!(reason.contains("640x480, 320x240"), "{reason}"),
            other => panic!("{other:?}"),
        }
        match check_roi("cam", Roi { x: 8, y: 0, width: 320, height: 240 }, sensor, &f) {
            Err(V4lError::RoiNotOffered { reason, .. }) => assert!(reason.contains("no general ROI"), "{reason}"),
            other => panic!("{other:?}"),
        }
        for outside in [Roi { x: 640, y: 0, width: 2, height: 2 }, Roi { x: 0, y: 0, width: 641, height: 480 }, Roi { x: 0, y: 470, width: 2, height: 20 }] {
            assert!(matches!(check_roi("cam", outside, sensor, &f), Err(V4lError::OutOfRange { .. })), "{outside:?}");
        }
    }

    #[test]
    fn before_configure_every_command_is_a_wrong_state_and_nothing_is_opened() {
        let config = V4lConfig::new("cam", "/dev/video-vilcap-missing");
        let mut cam = V4lCamera::new(config, Arc::new(WallClock::new()));
        for e in [
            cam.set_exposure_secs(0.01).unwrap_err(),
            cam.set_gain_db(0.0).unwrap_err(),
            cam.set_pixel_format(PixelFormat::Mono8).unwrap_err(),
            cam.set_roi(Roi { x: 0, y: 0, width: 2, height: 2 }).unwrap_err(),
            cam.start_stream().unwrap_err(),
            cam.grab(0.1).unwrap_err(),
            cam.check_link().unwrap_err(),
            cam.on_activate().unwrap_err(),
        ] {
            assert_eq!(e.cause(), "wrong-state", "{e}");
            assert_eq!(e.device(), "cam");
        }
        assert!(!cam.is_streaming());
        assert_eq!((cam.sensor_size(), cam.exposure_range_secs()), ((0, 0), (0.0, 0.0)));
        assert!(cam.pixel_formats().is_empty());
        assert_eq!(cam.info().serial, "/dev/video-vilcap-missing");
        cam.on_deactivate().unwrap();
        cam.on_finalize().unwrap();
    }
}
