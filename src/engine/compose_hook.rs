//! What the engine asks of whoever composes probe patterns: the frame of the plan's
//! probe at one level for a pose's view, as drive values (row-major RGB in [0, 1]).
//! The engine knows nothing of probes, calibrations or GPUs; the runner gives it one.
//! For a multiplexed plan it also composes a frame per region and predicts the light
//! of every (region, level) pair, which the engine's chooser weighs.

use crate::plan::View;
use std::sync::Arc;

pub trait PatternComposer: Send {
    /// Every region at `level`.
    fn compose(&mut self, level: i32, view: View, width: u32, height: u32) -> Result<Arc<[f32]>, String>;
    /// Region `l` at `levels[l]` (`None`: dark): a multiplexed frame.
    fn compose_regions(&mut self, levels: &[Option<i32>], view: View, width: u32, height: u32) -> Result<Arc<[f32]>, String>;
    /// The projector regions frames are composed over.
    fn region_count(&self) -> usize;
    /// Each (region, level) pair's predicted light on the reference normals at the
    /// object for a view (`vilcap_illumination::compose::level_light`), and the black's.
    fn level_light(&mut self, view: View) -> Result<vilcap_illumination::compose::LevelLight, String>;
}
