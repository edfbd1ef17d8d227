//! A twin camera's state as tests read it, and the faults they inject through it.

use std::sync::{Arc, Mutex, MutexGuard};

use super::camera::TwinCameraState;

/// Faults waiting to happen, counted down frame by frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CameraFaults {
    /// Pulled cable: every call is a transport error until reconnected.
    pub disconnected: bool,
    /// The next grabs skip this many frames each: the frame after a drop arrives one
    /// frame period later and its sequence number jumps.
    pub drop_next: u32,
    /// The next grabs deliver an incomplete buffer (a typed malformed-frame error).
    pub corrupt_next: u32,
    /// The next grabs deliver nothing: a timeout after the grab's safety bound.
    pub timeout_next: u32,
}

#[derive(Clone)]
pub struct TwinCameraHandle {
    pub(super) inner: Arc<Mutex<(TwinCameraState, CameraFaults)>>,
}

impl TwinCameraHandle {
    pub(super) fn lock(&self) -> MutexGuard<'_, (TwinCameraState, CameraFaults)> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
    pub fn state(&self) -> TwinCameraState {
        self.lock().0.clone()
    }
    pub fn faults(&self) -> CameraFaults {
        self.lock().1.clone()
    }
    /// Cut (`true`) or restore (`false`) the link.
    pub fn cut_link(&self, cut: bool) {
        self.lock().1.disconnected = cut;
    }
    pub fn drop_next_frames(&self, count: u32) {
        self.lock().1.drop_next = count;
    }
    pub fn corrupt_next_frames(&self, count: u32) {
        self.lock().1.corrupt_next = count;
    }
    pub fn time_out_next_grabs(&self, count: u32) {
        self.lock().1.timeout_next = count;
    }
    /// Room light reaching every photosite, whatever the projector shows.
    pub fn set_ambient_electrons_per_sec(&self, rate: f64) {
        self.lock().0.ambient_electrons_per_sec = if rate.is_finite() { rate.max(0.0) } else { 0.0 };
    }
}

/// The engine's tests switch faults on whichever simulated camera a dry run uses.
impl vilcap_api::SimCameraControl for TwinCameraHandle {
    fn state(&self) -> vilcap_api::SimCameraState {
        let s = self.lock();
        vilcap_api::SimCameraState {
            lifecycle: s.0.lifecycle,
            streaming: s.0.streaming,
            frames_grabbed: s.0.frames_grabbed,
            link_cut: s.1.disconnected,
            ambient_electrons_per_sec: s.0.ambient_electrons_per_sec,
        }
    }
    fn cut_link(&self, cut: bool) {
        TwinCameraHandle::cut_link(self, cut)
    }
    fn set_ambient_electrons_per_sec(&self, rate: f64) {
        TwinCameraHandle::set_ambient_electrons_per_sec(self, rate)
    }
}
