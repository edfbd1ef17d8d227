//! A tethered still camera as a [`Camera`]: its frames are the files it writes into a
//! folder. The camera itself is set on the camera (or by its tether program): here the
//! settings are what the next file is *expected* to have, and a file whose EXIF exposure
//! is off by more than the tolerance is refused.
//!
//! `grab` fires the shutter through an optional [`ShutterRelease`] (a tether command, a
//! remote), then waits for the next complete file up to its timeout. Errors follow the
//! simulators': no file in time is `Timeout` (as is a file still incomplete at the
//! timeout, naming it), a file that is there but unusable is `MalformedReply`, a folder
//! that is gone is `Transport`.

use crate::error::StillError;
use crate::folder::{StillFolder, WatchOptions};
use crate::matcher::ExposureTolerance;
use std::path::PathBuf;
use std::sync::Arc;
use vilcap_api::{
    Camera, CameraRead, CameraSettings, Clock, DeviceError, DeviceInfo, DeviceResult, Frame, Lifecycle, LifecycleState, PixelFormat, Roi,
};

/// Fires the camera for one exposure; returns when the shutter was released.
pub trait ShutterRelease: Send {
    fn release(&mut self, exposure_secs: f64, gain_db: f64) -> Result<(), String>;
}

#[derive(Debug, Clone, PartialEq)]
pub struct FolderCameraConfig {
    pub name: String,
    pub dir: PathBuf,
    /// The size every file must have (the camera's raw size).
    pub sensor_size: (u32, u32),
    /// The format every file must decode to.
    pub pixel_format: PixelFormat,
    pub exposure_range_secs: (f64, f64),
    /// ISO range; gains are relative to `watch.load.base_iso`.
    pub iso_range: (f64, f64),
    pub exposure_tolerance: ExposureTolerance,
    /// Files without ExposureTime take the set exposure (a manual lens on a camera that
    /// still records the shutter elsewhere; off by default, so such files are refused).
    pub assume_set_exposure: bool,
    pub watch: WatchOptions,
}

pub struct FolderCamera {
    config: FolderCameraConfig,
    settings: CameraSettings,
    clock: Arc<dyn Clock>,
    shutter: Option<Box<dyn ShutterRelease>>,
    folder: Option<StillFolder>,
    lifecycle: LifecycleState,
    frames_grabbed: u64,
}

impl std::fmt::Debug for FolderCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FolderCamera")
            .field("config", &self.config)
            .field("settings", &self.settings)
            .field("lifecycle", &self.lifecycle)
            .field("streaming", &self.folder.is_some())
            .field("shutter", &self.shutter.is_some())
            .field("frames_grabbed", &self.frames_grabbed)
            .finish()
    }
}

impl FolderCamera {
    pub fn new(config: FolderCameraConfig, clock: Arc<dyn Clock>) -> Self {
        let (width, height) = config.sensor_size;
        let settings = CameraSettings {
            exposure_secs: config.exposure_range_secs.0.max(0.01).min(config.exposure_range_secs.1),
            gain_db: 0.0f64.max(gain_db(&config, config.iso_range.0)).min(gain_db(&config, config.iso_range.1)),
            pixel_format: config.pixel_format,
            roi: Roi { x: 0, y: 0, width, height },
        };
        FolderCamera { config, settings, clock, shutter: None, folder: None, lifecycle: LifecycleState::Unconfigured, frames_grabbed: 0 }
    }

    pub fn with_shutter(mut self, shutter: Box<dyn ShutterRelease>) -> Self {
        self.shutter = Some(shutter);
        self
    }

    pub fn lifecycle_state(&self) -> LifecycleState {
        self.lifecycle
    }

    fn name(&self) -> String {
        self.config.name.clone()
    }

    fn link(&self) -> DeviceResult<()> {
        if self.config.dir.is_dir() {
            Ok(())
        } else {
            Err(DeviceError::Transport { device: self.name(), message: format!("folder {} is missing", self.config.dir.display()) })
        }
    }

    fn limit(&self, quantity: &str, requested: f64, (min, max): (f64, f64)) -> DeviceResult<()> {
        if requested.is_finite() && requested >= min && requested <= max {
            Ok(())
        } else {
            Err(DeviceError::Limit { device: self.name(), quantity: quantity.into(), requested, min, max })
        }
    }

    fn malformed(&self, reply: String, reason: String) -> DeviceError {
        DeviceError::MalformedReply { device: self.name(), reply, reason }
    }

    fn still_error(&self, e: StillError) -> DeviceError {
        match e {
            StillError::Timeout { dir, waited_secs } => {
                DeviceError::Timeout { device: self.name(), operation: format!("a new file in {}", dir.display()), after_secs: waited_secs }
            }
            StillError::Incomplete { path, reason, waited_secs } => DeviceError::Timeout {
                device: self.name(),
                operation: format!("{} to be complete ({reason})", path.display()),
                after_secs: waited_secs.unwrap_or(0.0),
            },
            StillError::Io { path, message } if !self.config.dir.is_dir() => {
                DeviceError::Transport { device: self.name(), message: format!("{}: {message}", path.display()) }
            }
            other => self.malformed(other.path().display().to_string(), other.to_string()),
        }
    }

    /// Checks a delivered file against what the camera was set to, and cuts the ROI.
    fn accept(&self, still: crate::StillFrame) -> DeviceResult<Frame> {
        let reply = still.path.display().to_string();
        let m = &still.frame.meta;
        if (m.width, m.height) != self.config.sensor_size {
            let (w, h) = self.config.sensor_size;
            return Err(self.malformed(reply, format!("the file is {}x{}, the camera's sensor {w}x{h}", m.width, m.height)));
        }
        if m.pixel_format != self.config.pixel_format {
            return Err(self.malformed(reply, format!("the file is {}, the camera delivers {}", m.pixel_format.name(), self.config.pixel_format.name())));
        }
        let tol = self.config.exposure_tolerance;
        if !tol.accepts(m.exposure_secs, self.settings.exposure_secs) {
            return Err(self.malformed(
                reply,
                format!(
                    "EXIF ExposureTime {} s, the camera was set to {} s ({:+.2} stops; tolerance ±{})",
                    m.exposure_secs,
                    self.settings.exposure_secs,
                    ExposureTolerance::stops_between(m.exposure_secs, self.settings.exposure_secs),
                    tol.stops
                ),
            ));
        }
        Ok(crop(still.frame, self.settings.roi))
    }
}

fn gain_db(config: &FolderCameraConfig, iso: f64) -> f64 {
    20.0 * (iso / config.watch.load.base_iso).log10()
}

fn crop(mut frame: Frame, roi: Roi) -> Frame {
    let (w, h) = (frame.meta.width, frame.meta.height);
    if roi == (Roi { x: 0, y: 0, width: w, height: h }) {
        return frame;
    }
    let c = frame.meta.pixel_format.channels();
    let mut out = Vec::with_capacity(roi.width as usize * roi.height as usize * c);
    for row in roi.y..roi.y + roi.height {
        let start = (row as usize * w as usize + roi.x as usize) * c;
        out.extend_from_slice(&frame.samples[start..start + roi.width as usize * c]);
    }
    frame.samples = out;
    frame.meta.width = roi.width;
    frame.meta.height = roi.height;
    frame
}

impl Lifecycle for FolderCamera {
    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            name: self.name(),
            driver: "still".into(),
            model: format!("tethered still camera writing {}x{} {} into {}", self.config.sensor_size.0, self.config.sensor_size.1, self.config.pixel_format.name(), self.config.dir.display()),
            serial: format!("STILL-{}", self.config.name),
            firmware: env!("CARGO_PKG_VERSION").into(),
        }
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        self.link()?;
        self.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        self.link()?;
        self.lifecycle = LifecycleState::Active;
        Ok(())
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        self.folder = None;
        self.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        self.folder = None;
        self.lifecycle = LifecycleState::Finalized;
        Ok(())
    }
}

impl CameraRead for FolderCamera {
    fn settings(&self) -> CameraSettings {
        self.settings.clone()
    }
    fn sensor_size(&self) -> (u32, u32) {
        self.config.sensor_size
    }
    fn exposure_range_secs(&self) -> (f64, f64) {
        self.config.exposure_range_secs
    }
    fn gain_range_db(&self) -> (f64, f64) {
        (gain_db(&self.config, self.config.iso_range.0), gain_db(&self.config, self.config.iso_range.1))
    }
    fn pixel_formats(&self) -> Vec<PixelFormat> {
        vec![self.config.pixel_format]
    }
    fn is_streaming(&self) -> bool {
        self.folder.is_some()
    }
    fn check_link(&self) -> DeviceResult<()> {
        self.link()
    }
}

impl Camera for FolderCamera {
    fn set_exposure_secs(&mut self, exposure_secs: f64) -> DeviceResult<()> {
        self.limit("exposure_secs", exposure_secs, self.exposure_range_secs())?;
        self.settings.exposure_secs = exposure_secs;
        Ok(())
    }
    fn set_gain_db(&mut self, gain_db: f64) -> DeviceResult<()> {
        self.limit("gain_db", gain_db, self.gain_range_db())?;
        self.settings.gain_db = gain_db;
        Ok(())
    }
    fn set_pixel_format(&mut self, format: PixelFormat) -> DeviceResult<()> {
        if format != self.config.pixel_format {
            return Err(DeviceError::Unsupported {
                device: self.name(),
                what: format!("pixel format {} (the files are {})", format.name(), self.config.pixel_format.name()),
            });
        }
        Ok(())
    }
    fn set_roi(&mut self, roi: Roi) -> DeviceResult<()> {
        let (w, h) = self.config.sensor_size;
        if roi.width == 0 || roi.height == 0 || roi.x.saturating_add(roi.width) > w || roi.y.saturating_add(roi.height) > h {
            return Err(DeviceError::Limit { device: self.name(), quantity: "roi".into(), requested: roi.x.saturating_add(roi.width) as f64, min: 1.0, max: w as f64 });
        }
        // An odd offset would make the mosaic start on G or B and the frame no longer RGGB.
        if self.config.pixel_format == PixelFormat::BayerRggb16 && (roi.x % 2 == 1 || roi.y % 2 == 1) {
            return Err(DeviceError::Unsupported { device: self.name(), what: format!("ROI offset ({}, {}) on an RGGB mosaic: offsets must be even", roi.x, roi.y) });
        }
        self.settings.roi = roi;
        Ok(())
    }
    fn start_stream(&mut self) -> DeviceResult<()> {
        self.link()?;
        // A new watch each stream: files written while not streaming answer no grab.
        let mut watch = self.config.watch.clone();
        watch.load.camera_name = self.config.name.clone();
        let folder = StillFolder::watch_with_clock(&self.config.dir, watch, self.clock.clone()).map_err(|e| self.still_error(e))?;
        self.folder = Some(folder);
        Ok(())
    }
    fn stop_stream(&mut self) -> DeviceResult<()> {
        self.folder = None;
        Ok(())
    }
    fn grab(&mut self, timeout_secs: f64) -> DeviceResult<Frame> {
        if self.folder.is_none() {
            return Err(DeviceError::WrongState { device: self.name(), operation: "grab".into(), state: "not streaming".into() });
        }
        let exposure_start = self.clock.now();
        if let Some(shutter) = self.shutter.as_mut() {
            shutter
                .release(self.settings.exposure_secs, self.settings.gain_db)
                .map_err(|message| DeviceError::DeviceReported { device: self.config.name.clone(), code: -1, message: format!("shutter release: {message}") })?;
        }
        let stated = self.config.assume_set_exposure.then_some(self.settings.exposure_secs);
        let result = match self.folder.as_mut() {
            Some(folder) => {
                folder.options_mut().load.stated_exposure_secs = stated;
                folder.next_frame_since(exposure_start, timeout_secs)
            }
            None => return Err(DeviceError::WrongState { device: self.name(), operation: "grab".into(), state: "not streaming".into() }),
        };
        let still = result.map_err(|e| self.still_error(e))?;
        let mut frame = self.accept(still)?;
        self.frames_grabbed += 1;
        frame.meta.sequence_number = self.frames_grabbed;
        Ok(frame)
    }
}
