//! What the engine hands on after a pose is committed: each camera's pose image `H`
//! with where the pan/tilt unit stood. The engine knows nothing of meshes or SLFs; the
//! runner gives it a sink (the SLF core's stream, `slf_stream.rs`) that turns committed
//! poses into an SLF beside the records. A sink's failure never touches the records:
//! they are committed before it is called, and the pose is not captured again.

use vilcap_api::PanTiltPosition;

pub struct CommittedPose<'a> {
    pub pose_index: usize,
    pub camera: &'a str,
    /// Where the unit reported itself at the pose's checkpoint.
    pub pan_tilt: PanTiltPosition,
    pub width: u32,
    pub height: u32,
    /// `H`, the pose result's values (counts per second), row-major.
    pub value: &'a [f32],
    /// 1 where `H` is valid, 0 where not (saturated, the witness card, never lit).
    pub valid: &'a [f32],
    pub variance: &'a [f32],
}

pub trait PoseSink: Send {
    fn committed(&mut self, pose: &CommittedPose) -> Result<(), String>;
    /// How much an image from each candidate view would add (the adaptive segment's
    /// `slf-quality` chooser); `None`: this sink cannot say.
    fn view_scores(&mut self, _candidates: &[crate::plan::View]) -> Option<Vec<f64>> {
        None
    }
}
