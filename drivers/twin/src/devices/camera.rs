//! The twin's camera: it renders the rig at the moment it exposes and turns the light
//! into counts with the sensor model, on the engine's clock.
//!
//! A grab: `t0 = now`; the board's pose at mid-exposure; what the screen showed over
//! `[t0, t0 + Δt]` (a pattern change inside the exposure mixes both by time, which is
//! what a late frame looks like); radiance → photosite rate (× the white signal, × the
//! flat field `V(u)`, × the lamp's brightness, + room light), mosaicked for a Bayer sensor or averaged over the
//! channels for a mono one; electrons, noise and counts with a seed from the run seed,
//! the camera's name and `t0`; then the clock sleeps the exposure and the readout.

use std::sync::{Arc, Mutex};
use vilcap_api::{
    Camera, CameraRead, CameraSettings, Clock, ClockTime, DeviceError, DeviceInfo, DeviceResult, Frame, Lifecycle, LifecycleState,
    PixelFormat, Roi,
};
use vilcap_scene::rig::{CameraSpec, SimulationSpec};

use super::faults::{CameraFaults, TwinCameraHandle};
use super::render_cache::RenderCache;
use super::scene::{BoardPoseSource, RenderRequest, SceneRenderer};
use super::screen_timeline::ScreenTimeline;
use crate::sensor::{exposure_seed, BayerPattern, FrameStamp, Image, Response, SensorModel};

/// Everything a twin camera is, apart from the world it looks at.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinCameraConfig {
    pub name: String,
    /// Index of this camera in the rig (what the renderer is asked for).
    pub camera_index: usize,
    pub width_px: u32,
    pub height_px: u32,
    pub exposure_range_secs: (f64, f64),
    pub gain_range_db: (f64, f64),
    pub readout_secs: f64,
    pub pixel_formats: Vec<PixelFormat>,
    /// The sensor at 0 dB (gain, and the Bayer pattern, follow the settings). Its
    /// quantum efficiency is 1: rates are stated in electrons.
    pub sensor: SensorModel,
    /// Electrons per second a photosite collects from radiance 1 (a white Lambertian
    /// object under a full-white screen).
    pub white_signal_electrons_per_sec: f64,
    /// `1 − V` at the image corners (vignetting), falling off with the squared radius.
    pub vignetting_at_corner: f64,
    /// The projector lamp's brightness over the run (warm-up, drift): it scales all the
    /// projector's light this camera sees.
    pub lamp: super::lamp::LampModel,
    /// The run seed: every noise draw derives from it and the exposure's clock time.
    pub run_seed: u64,
    /// Worker threads for the sensor (the result does not depend on it).
    pub threads: usize,
}

impl TwinCameraConfig {
    /// `V(u)` at sensor pixel (col, row): `1 − vignetting_at_corner · r² / r²_corner`,
    /// r from the sensor's centre.
    pub fn flat_field_at(&self, col: u32, row: u32) -> f64 {
        crate::sensor::radial_flat_field(self.vignetting_at_corner, self.width_px, self.height_px, col, row)
    }

    /// From a rig file's camera and its simulation physics.
    pub fn from_rig(spec: &CameraSpec, physics: &SimulationSpec, camera_index: usize, run_seed: u64) -> Result<Self, String> {
        let mut pixel_formats = Vec::new();
        for name in &spec.pixel_formats {
            let format = match name.as_str() {
                "mono16" => PixelFormat::Mono16,
                "bayer-rggb16" => PixelFormat::BayerRggb16,
                other => return Err(format!("camera {}: the twin simulates mono16 and bayer-rggb16 sensors, not {other}", spec.name)),
            };
            pixel_formats.push(format);
        }
        if pixel_formats.is_empty() {
            return Err(format!("camera {}: no pixel format", spec.name));
        }
        let sensor = SensorModel {
            quantum_efficiency: 1.0,
            electrons_per_count: physics.electrons_per_count,
            read_noise_electrons: physics.read_noise_electrons,
            full_well_electrons: physics.full_well_electrons,
            dark_current_electrons_per_sec: physics.dark_current_electrons_per_sec,
            pedestal_counts: spec.pedestal_counts,
            bit_depth: spec.bit_depth,
            gain_db: 0.0,
            response: Response::Identity,
            bayer: None,
        };
        sensor.validate().map_err(|e| format!("camera {}: {e}", spec.name))?;
        Ok(TwinCameraConfig {
            name: spec.name.clone(),
            camera_index,
            width_px: spec.width_px,
            height_px: spec.height_px,
            exposure_range_secs: (spec.exposure_min_secs, spec.exposure_max_secs),
            gain_range_db: (spec.gain_min_db, spec.gain_max_db),
            readout_secs: spec.readout_secs,
            pixel_formats,
            sensor,
            white_signal_electrons_per_sec: physics.white_signal_electrons_per_sec,
            vignetting_at_corner: 0.0,
            lamp: super::lamp::LampModel::default(),
            run_seed,
            threads: 1,
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct TwinCameraState {
    pub lifecycle: LifecycleState,
    pub streaming: bool,
    /// The sequence number of the last frame (dropped frames count: they were taken).
    pub frames_grabbed: u64,
    pub frames_dropped: u64,
    pub frames_corrupted: u64,
    pub grabs_timed_out: u64,
    pub ambient_electrons_per_sec: f64,
    pub last_exposure_start: Option<ClockTime>,
}

pub struct TwinCamera {
    config: TwinCameraConfig,
    settings: CameraSettings,
    pose: Arc<dyn BoardPoseSource>,
    screen: ScreenTimeline,
    renderer: Arc<dyn SceneRenderer>,
    clock: Arc<dyn Clock>,
    handle: TwinCameraHandle,
    cache: Mutex<RenderCache>,
}

impl TwinCamera {
    pub fn new(
        config: TwinCameraConfig,
        pose: Arc<dyn BoardPoseSource>,
        screen: ScreenTimeline,
        renderer: Arc<dyn SceneRenderer>,
        clock: Arc<dyn Clock>,
    ) -> Self {
        let (lo, hi) = config.exposure_range_secs;
        let settings = CameraSettings {
            exposure_secs: lo.max(0.01).min(hi),
            gain_db: config.gain_range_db.0,
            pixel_format: config.pixel_formats[0],
            roi: Roi { x: 0, y: 0, width: config.width_px, height: config.height_px },
        };
        let state = TwinCameraState {
            lifecycle: LifecycleState::Unconfigured,
            streaming: false,
            frames_grabbed: 0,
            frames_dropped: 0,
            frames_corrupted: 0,
            grabs_timed_out: 0,
            ambient_electrons_per_sec: 0.0,
            last_exposure_start: None,
        };
        TwinCamera {
            config,
            settings,
            pose,
            screen,
            renderer,
            clock,
            handle: TwinCameraHandle { inner: Arc::new(Mutex::new((state, CameraFaults::default()))) },
            cache: Mutex::new(RenderCache::default()),
        }
    }

    pub fn handle(&self) -> TwinCameraHandle {
        self.handle.clone()
    }

    fn name(&self) -> String {
        self.config.name.clone()
    }

    fn link(&self) -> DeviceResult<()> {
        if self.handle.lock().1.disconnected {
            return Err(DeviceError::Transport { device: self.name(), message: "simulated link cut".into() });
        }
        Ok(())
    }

    fn limit(&self, quantity: &str, requested: f64, (min, max): (f64, f64)) -> DeviceResult<()> {
        if requested.is_finite() && requested >= min && requested <= max {
            Ok(())
        } else {
            Err(DeviceError::Limit { device: self.name(), quantity: quantity.into(), requested, min, max })
        }
    }

    /// Radiance over the full sensor for an exposure from `start`, the screen's
    /// patterns mixed by the time each was up.
    fn radiance(&self, start: ClockTime, exposure_secs: f64) -> DeviceResult<Vec<[f64; 3]>> {
        let mid = start.plus_secs(exposure_secs / 2.0);
        let world_from_board = self.pose.world_from_board_at(mid);
        let intervals = self.screen.during(start, exposure_secs);
        let n = (self.config.width_px * self.config.height_px) as usize;
        let mut sum = vec![[0.0f64; 3]; n];
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        // All of it is the projector's light: the lamp's brightness over the exposure
        // scales it (warm-up and drift are far slower than an exposure).
        let lamp = self.config.lamp.mean_over(start, exposure_secs);
        for interval in &intervals {
            let frame = interval.frame.as_deref();
            let image = cache
                .get_or_render(&world_from_board, frame, || {
                    let request = RenderRequest { camera_index: self.config.camera_index, world_from_board: &world_from_board, screen: frame, code_light: true };
                    self.renderer.render(&request)
                })
                .map_err(|e| DeviceError::DeviceReported { device: self.name(), code: 0, message: format!("twin render failed: {e}") })?;
            if image.pixels().len() != n {
                return Err(DeviceError::DeviceReported {
                    device: self.name(),
                    code: 0,
                    message: format!("twin render is {}x{}, the sensor {}x{}", image.width(), image.height(), self.config.width_px, self.config.height_px),
                });
            }
            let share = interval.fraction * lamp;
            for (s, p) in sum.iter_mut().zip(image.pixels()) {
                for c in 0..3 {
                    s[c] += share * p[c];
                }
            }
        }
        Ok(sum)
    }

    /// Photosite rates (electrons per second) over the ROI.
    fn photosite_rates(&self, radiance: &[[f64; 3]]) -> DeviceResult<Image<f64>> {
        let Roi { x: x0, y: y0, width, height } = self.settings.roi;
        let ambient = self.handle.lock().0.ambient_electrons_per_sec;
        let bayer = self.settings.pixel_format == PixelFormat::BayerRggb16;
        let mut out = Vec::with_capacity((width * height) as usize);
        for row in y0..y0 + height {
            for col in x0..x0 + width {
                let p = radiance[(row * self.config.width_px + col) as usize];
                let flat = self.config.flat_field_at(col, row);
                // The mosaic is laid on the sensor, so a photosite's colour follows its
                // sensor coordinates, not the ROI's.
                let value = if bayer { p[BayerPattern::Rggb.channel_at(col, row)] } else { (p[0] + p[1] + p[2]) / 3.0 };
                out.push((value * flat * self.config.white_signal_electrons_per_sec + ambient).max(0.0));
            }
        }
        Image::new(width, height, out).map_err(|e| DeviceError::DeviceReported { device: self.name(), code: 0, message: e.to_string() })
    }

    fn sensor(&self) -> SensorModel {
        let mut s = self.config.sensor.clone();
        s.gain_db = self.settings.gain_db;
        s.bayer = (self.settings.pixel_format == PixelFormat::BayerRggb16).then_some(BayerPattern::Rggb);
        s
    }

    fn frame_period_secs(&self) -> f64 {
        self.settings.exposure_secs + self.config.readout_secs
    }
}

impl Lifecycle for TwinCamera {
    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            name: self.name(),
            driver: "twin".into(),
            model: format!("twin camera {}x{} {}-bit", self.config.width_px, self.config.height_px, self.config.sensor.bit_depth),
            serial: format!("TWIN-CAM-{}", self.config.name),
            firmware: env!("CARGO_PKG_VERSION").into(),
        }
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        self.link()?;
        self.handle.lock().0.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        self.link()?;
        self.handle.lock().0.lifecycle = LifecycleState::Active;
        Ok(())
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        self.link()?;
        let mut s = self.handle.lock();
        s.0.streaming = false;
        s.0.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        let mut s = self.handle.lock();
        s.0.streaming = false;
        s.0.lifecycle = LifecycleState::Finalized;
        Ok(())
    }
}

impl CameraRead for TwinCamera {
    fn settings(&self) -> CameraSettings {
        self.settings.clone()
    }
    fn sensor_size(&self) -> (u32, u32) {
        (self.config.width_px, self.config.height_px)
    }
    fn exposure_range_secs(&self) -> (f64, f64) {
        self.config.exposure_range_secs
    }
    fn gain_range_db(&self) -> (f64, f64) {
        self.config.gain_range_db
    }
    fn pixel_formats(&self) -> Vec<PixelFormat> {
        self.config.pixel_formats.clone()
    }
    fn is_streaming(&self) -> bool {
        self.handle.lock().0.streaming
    }
    fn check_link(&self) -> DeviceResult<()> {
        self.link()
    }
}

impl Camera for TwinCamera {
    fn set_exposure_secs(&mut self, exposure_secs: f64) -> DeviceResult<()> {
        self.limit("exposure_secs", exposure_secs, self.config.exposure_range_secs)?;
        self.link()?;
        self.settings.exposure_secs = exposure_secs;
        Ok(())
    }
    fn set_gain_db(&mut self, gain_db: f64) -> DeviceResult<()> {
        self.limit("gain_db", gain_db, self.config.gain_range_db)?;
        self.link()?;
        self.settings.gain_db = gain_db;
        Ok(())
    }
    fn set_pixel_format(&mut self, format: PixelFormat) -> DeviceResult<()> {
        if !self.config.pixel_formats.contains(&format) {
            return Err(DeviceError::Unsupported { device: self.name(), what: format!("pixel format {}", format.name()) });
        }
        self.link()?;
        self.settings.pixel_format = format;
        Ok(())
    }
    fn set_roi(&mut self, roi: Roi) -> DeviceResult<()> {
        let (w, h) = (self.config.width_px, self.config.height_px);
        let fits = roi.width > 0 && roi.height > 0 && roi.x.checked_add(roi.width).is_some_and(|r| r <= w) && roi.y.checked_add(roi.height).is_some_and(|b| b <= h);
        // A Bayer ROI must start on the mosaic's 2 × 2 grid, or its colours would shift.
        let on_grid = self.settings.pixel_format != PixelFormat::BayerRggb16 || (roi.x.is_multiple_of(2) && roi.y.is_multiple_of(2));
        if !(fits && on_grid) {
            return Err(DeviceError::Limit {
                device: self.name(),
                quantity: "roi".into(),
                requested: roi.x.saturating_add(roi.width) as f64,
                min: 1.0,
                max: w as f64,
            });
        }
        self.link()?;
        self.settings.roi = roi;
        Ok(())
    }
    fn start_stream(&mut self) -> DeviceResult<()> {
        self.link()?;
        self.handle.lock().0.streaming = true;
        Ok(())
    }
    fn stop_stream(&mut self) -> DeviceResult<()> {
        self.link()?;
        self.handle.lock().0.streaming = false;
        Ok(())
    }

    fn grab(&mut self, timeout_secs: f64) -> DeviceResult<Frame> {
        self.link()?;
        let (timeout, drop, corrupt) = {
            let mut s = self.handle.lock();
            if !s.0.streaming {
                return Err(DeviceError::WrongState { device: self.name(), operation: "grab".into(), state: "not streaming".into() });
            }
            let f = &mut s.1;
            let take = |n: &mut u32| {
                let had = *n > 0;
                *n = n.saturating_sub(1);
                had
            };
            (take(&mut f.timeout_next), take(&mut f.drop_next), take(&mut f.corrupt_next))
        };
        if timeout {
            self.clock.sleep_secs(timeout_secs);
            self.handle.lock().0.grabs_timed_out += 1;
            return Err(DeviceError::Timeout { device: self.name(), operation: "frame".into(), after_secs: timeout_secs });
        }
        if drop {
            // The frame was exposed and lost on the way: the camera moves on to the next.
            self.clock.sleep_secs(self.frame_period_secs());
            let mut s = self.handle.lock();
            s.0.frames_grabbed += 1;
            s.0.frames_dropped += 1;
        }
        let exposure_secs = self.settings.exposure_secs;
        let start = self.clock.now();
        let radiance = self.radiance(start, exposure_secs)?;
        let rates = self.photosite_rates(&radiance)?;
        let sensor = self.sensor();
        let seed = exposure_seed(self.config.run_seed, &self.config.name, start.nanos);
        let raw = sensor
            .expose(&rates, exposure_secs, seed, self.config.threads)
            .map_err(|e| DeviceError::DeviceReported { device: self.name(), code: 0, message: e.to_string() })?;
        self.clock.sleep_secs(exposure_secs + self.config.readout_secs);
        self.link()?;
        let sequence_number = {
            let mut s = self.handle.lock();
            s.0.frames_grabbed += 1;
            s.0.last_exposure_start = Some(start);
            if corrupt {
                s.0.frames_corrupted += 1;
            }
            s.0.frames_grabbed
        };
        if corrupt {
            let bytes = raw.samples.len() * 2;
            return Err(DeviceError::MalformedReply {
                device: self.name(),
                reply: format!("frame {sequence_number}"),
                reason: format!("incomplete buffer: {} of {bytes} bytes arrived", bytes / 2),
            });
        }
        let stamp = FrameStamp {
            camera: self.name(),
            sequence_number,
            exposure_start: start,
            received: self.clock.now(),
            device_timestamp_secs: Some(start.secs_f64()),
        };
        sensor.to_frame(&raw, stamp).map_err(|e| DeviceError::DeviceReported { device: self.name(), code: 0, message: e.to_string() })
    }
}
