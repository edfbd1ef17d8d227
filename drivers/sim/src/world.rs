//! What couples the simulated devices: the pan/tilt's state and what the projector
//! shows, read by the cameras.

use crate::pan_tilt::SimPanTiltHandle;
use crate::projector::SimProjectorHandle;

#[derive(Clone)]
pub struct SimWorld {
    pub pan_tilt: SimPanTiltHandle,
    pub projector: SimProjectorHandle,
    /// The run seed: every noise draw derives from it and the clock time of the draw.
    pub seed: u64,
    /// The rig's frame code (`[sync]`): the cameras draw the witness card it lights.
    pub frame_code: Option<vilcap_api::FrameCodeLayout>,
}
