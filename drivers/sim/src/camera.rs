//! A camera whose picture is a lit disc (the object) over a dark background, with
//! noise in electrons as image-formation.md states it: Poisson photon and dark noise,
//! Gaussian read noise, full-well clipping, a pedestal, quantisation to the bit depth.
//! The disc's brightness follows the projector's mean drive, and its texture turns
//! with the pan/tilt, so frames differ from pose to pose. Where the rig has a frame
//! code, the witness card's cells show the code of what the projector shows.

use crate::noise::rng_for;
use crate::world::SimWorld;
use rand_distr::{Distribution, Normal, Poisson};
use std::sync::{Arc, Mutex, MutexGuard};
use vilcap_api::{
    Camera, CameraRead, CameraSettings, Clock, CodeView, DeviceError, DeviceInfo, DeviceResult, Frame, FrameMeta, Lifecycle,
    LifecycleState, PixelFormat, Roi, SimCameraControl, SimCameraHandle, SimCameraState,
};
use vilcap_scene::rig::{CameraSpec, SimulationSpec};

/// The plain simulated camera's shared state: its handle is `PlainCameraHandle`.
#[derive(Clone)]
pub struct PlainCameraHandle {
    inner: Arc<Mutex<SimCameraState>>,
}

impl PlainCameraHandle {
    fn lock(&self) -> MutexGuard<'_, SimCameraState> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl SimCameraControl for PlainCameraHandle {
    fn state(&self) -> SimCameraState {
        self.lock().clone()
    }
    fn cut_link(&self, cut: bool) {
        self.lock().link_cut = cut;
    }
    fn set_ambient_electrons_per_sec(&self, rate: f64) {
        self.lock().ambient_electrons_per_sec = rate.max(0.0);
    }
}

pub struct SimCamera {
    spec: CameraSpec,
    physics: SimulationSpec,
    settings: CameraSettings,
    world: SimWorld,
    clock: Arc<dyn Clock>,
    handle: PlainCameraHandle,
    /// Where this camera sees the witness card's cells.
    code_view: Option<CodeView>,
}

/// The witness card's signal under a lit cell, as a multiple of the white screen's.
const CARD_SIGNAL_REL: f64 = 1.5;

/// Light of a black projector, as a fraction of white (the black level lights the
/// object in every frame; image-formation.md).
const BLACK_LEVEL_FRACTION: f64 = 0.002;

impl SimCamera {
    pub fn new(spec: &CameraSpec, physics: &SimulationSpec, world: SimWorld, clock: Arc<dyn Clock>) -> Self {
        let settings = CameraSettings {
            exposure_secs: spec.exposure_min_secs.max(0.01).min(spec.exposure_max_secs),
            gain_db: spec.gain_min_db,
            pixel_format: PixelFormat::Mono16,
            roi: Roi { x: 0, y: 0, width: spec.width_px, height: spec.height_px },
        };
        let state = SimCameraState {
            lifecycle: LifecycleState::Unconfigured,
            streaming: false,
            frames_grabbed: 0,
            link_cut: false,
            ambient_electrons_per_sec: 0.0,
        };
        SimCamera {
            spec: spec.clone(),
            physics: physics.clone(),
            settings,
            world,
            clock,
            handle: PlainCameraHandle { inner: Arc::new(Mutex::new(state)) },
            code_view: None,
        }
    }

    /// Draw the witness card's cells where this camera sees them.
    pub fn with_code_view(mut self, view: Option<CodeView>) -> Self {
        self.code_view = view;
        self
    }

    /// Per sensor pixel inside a card cell, the cell's drive value for what the
    /// projector shows now (0 while it is blank).
    fn card_drive(&self, col: u32, row: u32, drives: &[f32]) -> Option<f64> {
        let view = self.code_view.as_ref()?;
        let cell = view.cells.iter().position(|c| c.contains(col, row))?;
        Some(drives.get(cell).copied().unwrap_or(0.0) as f64)
    }

    pub fn handle(&self) -> SimCameraHandle {
        SimCameraHandle(Arc::new(self.handle.clone()))
    }

    fn link(&self) -> DeviceResult<MutexGuard<'_, SimCameraState>> {
        let s = self.handle.lock();
        if s.link_cut {
            return Err(DeviceError::Transport { device: self.spec.name.clone(), message: "simulated link cut".into() });
        }
        Ok(s)
    }

    fn limit(&self, quantity: &str, requested: f64, (min, max): (f64, f64)) -> DeviceResult<()> {
        if requested.is_finite() && requested >= min && requested <= max {
            Ok(())
        } else {
            Err(DeviceError::Limit { device: self.spec.name.clone(), quantity: quantity.into(), requested, min, max })
        }
    }

    /// Albedo of the object at normalised image coordinates, turning with the pan.
    fn albedo(x: f64, y: f64, pan_rad: f64, tilt_rad: f64) -> f64 {
        let r2 = x * x + y * y;
        if r2 > 0.36 {
            return 0.0;
        }
        let angle = y.atan2(x) + pan_rad;
        0.5 + 0.3 * (4.0 * angle).cos() * (1.0 - r2 / 0.36) + 0.15 * (6.0 * (y + tilt_rad)).sin()
    }

    fn render(&self, exposure_start_nanos: u64) -> Vec<u16> {
        let Roi { x: x0, y: y0, width, height } = self.settings.roi;
        let (w, h) = (self.spec.width_px as f64, self.spec.height_px as f64);
        let pose = self.world.pan_tilt.position_now();
        let projector = self.world.projector.state();
        let drive = projector.mean_drive;
        let code = projector.last.and_then(|p| p.frame_code).filter(|_| !projector.blank);
        let drives = match (&self.world.frame_code, code) {
            (Some(layout), Some(code)) => layout.cell_drives(code),
            _ => Vec::new(),
        };
        let luminance = (drive[0] as f64 + drive[1] as f64 + drive[2] as f64) / 3.0;
        let screen = self.physics.white_signal_electrons_per_sec * (luminance + BLACK_LEVEL_FRACTION);
        let exposure = self.settings.exposure_secs;
        let ambient = self.handle.lock().ambient_electrons_per_sec;
        let gain = 10f64.powf(self.settings.gain_db / 20.0);
        let k = self.physics.electrons_per_count / gain;
        let max_counts = ((1u32 << self.spec.bit_depth) - 1) as f64;
        let read = Normal::new(0.0, self.physics.read_noise_electrons).ok();
        // One generator per frame, drawn in row-major order: the frame is a function of
        // the run seed, the camera and the exposure's clock time alone.
        let mut rng = rng_for(self.world.seed, &self.spec.name, exposure_start_nanos);
        let mut out = Vec::with_capacity((width * height) as usize);
        for row in y0..y0 + height {
            for col in x0..x0 + width {
                let x = (col as f64 + 0.5) / w - 0.5;
                let y = ((row as f64 + 0.5) / h - 0.5) * h / w;
                let lit = match self.card_drive(col, row, &drives) {
                    Some(d) => self.physics.white_signal_electrons_per_sec * CARD_SIGNAL_REL * (d + BLACK_LEVEL_FRACTION),
                    None => screen * Self::albedo(x, y, pose.pan_rad, pose.tilt_rad),
                };
                let mean_e = (lit
                    + ambient
                    + self.physics.dark_current_electrons_per_sec)
                    * exposure;
                let photons = if mean_e > 0.0 {
                    Poisson::new(mean_e).map(|p| p.sample(&mut rng)).unwrap_or(mean_e)
                } else {
                    0.0
                };
                let e = (photons + read.map(|n| n.sample(&mut rng)).unwrap_or(0.0)).min(self.physics.full_well_electrons);
                let z = (e / k + self.spec.pedestal_counts).round().clamp(0.0, max_counts);
                out.push(z as u16);
            }
        }
        out
    }
}

impl Lifecycle for SimCamera {
    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            name: self.spec.name.clone(),
            driver: "sim".into(),
            model: format!("plain simulated camera {}x{} {}-bit", self.spec.width_px, self.spec.height_px, self.spec.bit_depth),
            serial: format!("SIM-CAM-{}", self.spec.name),
            firmware: env!("CARGO_PKG_VERSION").into(),
        }
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        self.link()?.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        self.link()?.lifecycle = LifecycleState::Active;
        Ok(())
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        let mut s = self.link()?;
        s.streaming = false;
        s.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        let mut s = self.handle.lock();
        s.streaming = false;
        s.lifecycle = LifecycleState::Finalized;
        Ok(())
    }
}

impl CameraRead for SimCamera {
    fn settings(&self) -> CameraSettings {
        self.settings.clone()
    }
    fn sensor_size(&self) -> (u32, u32) {
        (self.spec.width_px, self.spec.height_px)
    }
    fn exposure_range_secs(&self) -> (f64, f64) {
        (self.spec.exposure_min_secs, self.spec.exposure_max_secs)
    }
    fn gain_range_db(&self) -> (f64, f64) {
        (self.spec.gain_min_db, self.spec.gain_max_db)
    }
    fn pixel_formats(&self) -> Vec<PixelFormat> {
        vec![PixelFormat::Mono16]
    }
    fn is_streaming(&self) -> bool {
        self.handle.lock().streaming
    }
    fn check_link(&self) -> DeviceResult<()> {
        self.link().map(drop)
    }
}

impl Camera for SimCamera {
    fn set_exposure_secs(&mut self, exposure_secs: f64) -> DeviceResult<()> {
        self.limit("exposure_secs", exposure_secs, self.exposure_range_secs())?;
        drop(self.link()?);
        self.settings.exposure_secs = exposure_secs;
        Ok(())
    }
    fn set_gain_db(&mut self, gain_db: f64) -> DeviceResult<()> {
        self.limit("gain_db", gain_db, self.gain_range_db())?;
        drop(self.link()?);
        self.settings.gain_db = gain_db;
        Ok(())
    }
    fn set_pixel_format(&mut self, format: PixelFormat) -> DeviceResult<()> {
        if format != PixelFormat::Mono16 {
            return Err(DeviceError::Unsupported { device: self.spec.name.clone(), what: format!("pixel format {}", format.name()) });
        }
        drop(self.link()?);
        Ok(())
    }
    fn set_roi(&mut self, roi: Roi) -> DeviceResult<()> {
        if roi.width == 0 || roi.height == 0 || roi.x + roi.width > self.spec.width_px || roi.y + roi.height > self.spec.height_px {
            return Err(DeviceError::Limit {
                device: self.spec.name.clone(),
                quantity: "roi".into(),
                requested: (roi.x + roi.width) as f64,
                min: 1.0,
                max: self.spec.width_px as f64,
            });
        }
        drop(self.link()?);
        self.settings.roi = roi;
        Ok(())
    }
    fn start_stream(&mut self) -> DeviceResult<()> {
        self.link()?.streaming = true;
        Ok(())
    }
    fn stop_stream(&mut self) -> DeviceResult<()> {
        self.link()?.streaming = false;
        Ok(())
    }
    fn grab(&mut self, _timeout_secs: f64) -> DeviceResult<Frame> {
        {
            let s = self.link()?;
            if !s.streaming {
                return Err(DeviceError::WrongState { device: self.spec.name.clone(), operation: "grab".into(), state: "not streaming".into() });
            }
        }
        let exposure_start = self.clock.now();
        let samples = self.render(exposure_start.nanos);
        self.clock.sleep_secs(self.settings.exposure_secs + self.spec.readout_secs);
        let mut s = self.link()?;
        s.frames_grabbed += 1;
        let roi = self.settings.roi;
        Ok(Frame {
            meta: FrameMeta {
                camera: self.spec.name.clone(),
                sequence_number: s.frames_grabbed,
                exposure_secs: self.settings.exposure_secs,
                gain_db: self.settings.gain_db,
                pixel_format: PixelFormat::Mono16,
                bit_depth: self.spec.bit_depth,
                pedestal_counts: self.spec.pedestal_counts,
                exposure_start,
                device_timestamp_secs: Some(exposure_start.secs_f64()),
                received: self.clock.now(),
                width: roi.width,
                height: roi.height,
            },
            samples,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build_sim_rig;
    use vilcap_api::compliance::CameraSuite;
    use vilcap_api::{PanTiltPosition, VirtualClock};

    #[test]
    fn the_plain_simulator_passes_the_camera_compliance_suite() {
        let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
        let rig = vilcap_scene::RigFile::parse(include_str!("../../../calibration/sim/rig.toml"), "rig.toml").unwrap();
        let sim = build_sim_rig(&rig, 1, PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, clock.clone());
        let camera = sim.cameras.into_iter().next().unwrap();
        CameraSuite { clock }.run(camera).unwrap();
    }
}
