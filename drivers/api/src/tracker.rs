//! Fiducial tracking: the board's pose in the rig frame, seen by a camera.

use crate::error::DeviceResult;
use crate::frame::Frame;
use nalgebra::Isometry3;

#[derive(Debug, Clone, PartialEq)]
pub struct BoardPose {
    pub world_from_board: Isometry3<f64>,
    /// RMS reprojection residual of the detected tag corners.
    pub residual_px: f64,
    pub tags_seen: usize,
}

pub trait FiducialTracker: Send {
    /// The board pose in a frame, or `None` when too few tags are seen.
    fn board_pose(&mut self, frame: &Frame) -> DeviceResult<Option<BoardPose>>;
}
