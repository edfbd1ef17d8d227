//! A projector that remembers what it shows and when it was presented: latency is
//! `latency_frames` refresh periods on the clock.

use std::sync::{Arc, Mutex, MutexGuard};
use vilcap_api::{
    Clock, DeviceError, DeviceInfo, DeviceResult, Lifecycle, LifecycleState, Presentation, PresentationSource, Projector,
    ProjectorFrame, ProjectorRead,
};

#[derive(Debug, Clone, PartialEq)]
pub struct SimProjectorState {
    pub lifecycle: LifecycleState,
    pub blank: bool,
    /// Mean drive value per primary of what is on the screen now.
    pub mean_drive: [f32; 3],
    pub last: Option<Presentation>,
    pub frames_shown: u64,
}

#[derive(Clone)]
pub struct SimProjectorHandle {
    inner: Arc<Mutex<SimProjectorState>>,
}

impl SimProjectorHandle {
    fn lock(&self) -> MutexGuard<'_, SimProjectorState> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
    pub fn state(&self) -> SimProjectorState {
        self.lock().clone()
    }
}

pub struct SimProjector {
    name: String,
    width_px: u32,
    height_px: u32,
    refresh_hz: f64,
    latency_frames: u32,
    clock: Arc<dyn Clock>,
    handle: SimProjectorHandle,
}

impl SimProjector {
    pub fn new(name: &str, width_px: u32, height_px: u32, refresh_hz: f64, latency_frames: u32, clock: Arc<dyn Clock>) -> Self {
        let state = SimProjectorState {
            lifecycle: LifecycleState::Unconfigured,
            blank: true,
            mean_drive: [0.0; 3],
            last: None,
            frames_shown: 0,
        };
        SimProjector {
            name: name.to_string(),
            width_px,
            height_px,
            refresh_hz,
            latency_frames,
            clock,
            handle: SimProjectorHandle { inner: Arc::new(Mutex::new(state)) },
        }
    }

    pub fn handle(&self) -> SimProjectorHandle {
        self.handle.clone()
    }

    fn present(&mut self, code: Option<u64>, mean: [f32; 3]) -> DeviceResult<Presentation> {
        if self.handle.lock().lifecycle != LifecycleState::Active {
            return Err(DeviceError::WrongState {
                device: self.name.clone(),
                operation: "show".into(),
                state: self.handle.lock().lifecycle.to_string(),
            });
        }
        self.clock.sleep_secs(self.latency_frames as f64 / self.refresh_hz);
        let p = Presentation { frame_code: code, presented_at: self.clock.now(), source: PresentationSource::Estimated };
        let mut s = self.handle.lock();
        s.blank = code.is_none();
        s.mean_drive = mean;
        s.last = Some(p);
        s.frames_shown += 1;
        Ok(p)
    }

    fn set_lifecycle(&self, l: LifecycleState) {
        self.handle.lock().lifecycle = l;
    }
}

impl Lifecycle for SimProjector {
    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            name: self.name.clone(),
            driver: "sim".into(),
            model: format!("plain simulated projector {}x{}", self.width_px, self.height_px),
            serial: format!("SIM-PJ-{}", self.name),
            firmware: env!("CARGO_PKG_VERSION").into(),
        }
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        self.set_lifecycle(LifecycleState::Inactive);
        Ok(())
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        self.set_lifecycle(LifecycleState::Active);
        Ok(())
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        // An inactive projector emits no light.
        let mut s = self.handle.lock();
        s.blank = true;
        s.mean_drive = [0.0; 3];
        s.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        self.set_lifecycle(LifecycleState::Finalized);
        Ok(())
    }
}

impl ProjectorRead for SimProjector {
    fn resolution(&self) -> (u32, u32) {
        (self.width_px, self.height_px)
    }
    fn refresh_hz(&self) -> f64 {
        self.refresh_hz
    }
    fn last_presentation(&self) -> Option<Presentation> {
        self.handle.lock().last
    }
    fn is_blank(&self) -> bool {
        self.handle.lock().blank
    }
}

impl Projector for SimProjector {
    fn show(&mut self, frame: &ProjectorFrame) -> DeviceResult<Presentation> {
        if (frame.width, frame.height) != (self.width_px, self.height_px) {
            return Err(DeviceError::Unsupported {
                device: self.name.clone(),
                what: format!("frame of {}x{} on a {}x{} projector", frame.width, frame.height, self.width_px, self.height_px),
            });
        }
        self.present(Some(frame.frame_code), frame.mean_drive())
    }
    fn blank(&mut self) -> DeviceResult<Presentation> {
        self.present(None, [0.0; 3])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_api::compliance::ProjectorSuite;
    use vilcap_api::VirtualClock;

    #[test]
    fn the_plain_simulator_passes_the_projector_compliance_suite() {
        let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
        let p = SimProjector::new("projector", 64, 48, 60.0, 2, clock.clone());
        ProjectorSuite { clock }.run(Box::new(p)).unwrap();
    }
}
