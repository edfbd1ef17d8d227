//! What tests and dry runs may do to any simulated camera, plain or twin: read its
//! state and switch its faults. A contract of its own so the engine's tests hold for
//! whichever simulator a dry run uses.

use crate::lifecycle::LifecycleState;
use std::sync::Arc;

#[derive(Debug, Clone, PartialEq)]
pub struct SimCameraState {
    pub lifecycle: LifecycleState,
    pub streaming: bool,
    /// Frames taken so far (the last sequence number).
    pub frames_grabbed: u64,
    pub link_cut: bool,
    /// Room light reaching every photosite, whatever the projector shows.
    pub ambient_electrons_per_sec: f64,
}

/// Implemented by each simulator's camera handle.
pub trait SimCameraControl: Send + Sync {
    fn state(&self) -> SimCameraState;
    /// Cut (`true`) or restore (`false`) the link: calls fail as transport errors.
    fn cut_link(&self, cut: bool);
    fn set_ambient_electrons_per_sec(&self, rate: f64);
}

/// A simulated camera's handle, whichever simulator it belongs to.
#[derive(Clone)]
pub struct SimCameraHandle(pub Arc<dyn SimCameraControl>);

impl SimCameraHandle {
    pub fn state(&self) -> SimCameraState {
        self.0.state()
    }
    pub fn cut_link(&self, cut: bool) {
        self.0.cut_link(cut)
    }
    pub fn set_ambient_electrons_per_sec(&self, rate: f64) {
        self.0.set_ambient_electrons_per_sec(rate)
    }
}

/// What tests may do to a simulated projector whose light reaches the screen: hold the
/// previous pattern on it after the flip is reported (a late frame).
pub trait SimProjectorControl: Send + Sync {
    /// The next `count` frames reach the screen `late_by_secs` after they are reported
    /// presented.
    fn make_next_frames_late(&self, count: u32, late_by_secs: f64);
}
