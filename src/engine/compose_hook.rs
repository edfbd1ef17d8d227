//! What the engine asks of whoever composes probe patterns: the frame of the plan's
//! probe at one level for a pose's view, as drive values (row-major RGB in [0, 1]).
//! The engine knows nothing of probes, calibrations or GPUs; the runner gives it one.

use crate::plan::View;
use std::sync::Arc;

pub trait PatternComposer: Send {
    fn compose(&mut self, level: i32, view: View, width: u32, height: u32) -> Result<Arc<[f32]>, String>;
}
