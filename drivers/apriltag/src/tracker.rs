//! `AprilTagTracker`: the API's `FiducialTracker` on a board of tag36h11 tags. A frame
//! goes to grey (`frame_gray`), through the detector, to corners (`corners`), to the
//! board pose (`pose`), and through the camera's extrinsics to the rig frame.

use crate::board::Board;
use crate::corners::{tag_observations, CornerRefinement};
use crate::detector::{Detector, DetectorConfig};
use crate::error::AprilTagError;
use crate::frame_gray::frame_to_gray;
use crate::pose::{BoardPoseEstimate, PoseConfig, PoseSolver};
use nalgebra::Isometry3;
use vilcap_api::{BoardPose, DeviceError, DeviceResult, FiducialTracker, Frame};
use vilcap_scene::calibration::CameraIntrinsics;

#[derive(Debug, Clone, PartialEq)]
pub struct TrackerConfig {
    /// Detector settings; the tracker's default finds quads at full resolution
    /// (`quad_decimate = 1`) with `refine_edges`, where libapriltag's corners are best.
    pub detector: DetectorConfig,
    pub corners: CornerRefinement,
    pub pose: PoseConfig,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            detector: DetectorConfig {
                quad_decimate: 1.0,
                refine_edges: true,
                ..DetectorConfig::default()
            },
            corners: CornerRefinement::default(),
            pose: PoseConfig::default(),
        }
    }
}

/// A board seen by one calibrated camera.
pub struct AprilTagTracker {
    name: String,
    intrinsics: CameraIntrinsics,
    world_from_camera: Isometry3<f64>,
    cells_per_side: f64,
    corners: CornerRefinement,
    detector: Detector,
    solver: PoseSolver,
}

impl AprilTagTracker {
    /// `name` names the tracker in device errors. The intrinsics' `camera_from_world`
    /// is the camera's pose in the rig frame.
    pub fn new(name: &str, board: &Board, intrinsics: &CameraIntrinsics, config: &TrackerConfig) -> Result<AprilTagTracker, AprilTagError> {
        config.corners.validate()?;
        let solver = PoseSolver::new(board, intrinsics, &config.pose)?;
        Ok(AprilTagTracker {
            name: name.to_string(),
            intrinsics: intrinsics.clone(),
            world_from_camera: intrinsics.camera_from_world().inverse(),
            cells_per_side: board.tag_size_m / board.cell_size_m()?,
            corners: config.corners.clone(),
            detector: Detector::new(&config.detector)?,
            solver,
        })
    }

    /// The board's pose in the camera frame, with its fit, or `None` when too few tags
    /// are seen. The frame must be the calibrated camera's full image.
    pub fn estimate(&mut self, frame: &Frame) -> Result<Option<BoardPoseEstimate>, AprilTagError> {
        let k = &self.intrinsics;
        if (frame.meta.width, frame.meta.height) != (k.image_width_px, k.image_height_px) {
            return Err(AprilTagError::InvalidFrame {
                reason: format!(
                    "{}x{} px, but the camera is calibrated at {}x{} px (a region of interest or binning needs its own intrinsics)",
                    frame.meta.width, frame.meta.height, k.image_width_px, k.image_height_px
                ),
            });
        }
        let gray = frame_to_gray(frame)?;
        let detections = self.detector.detect(&gray)?;
        let observations = tag_observations(&detections, &gray, &self.corners, self.cells_per_side)?;
        self.solver.solve(&observations)
    }

    fn device_error(&self, e: AprilTagError) -> DeviceError {
        match e {
            AprilTagError::InvalidFrame { reason } => DeviceError::MalformedReply {
                device: self.name.clone(),
                reply: "frame".into(),
                reason,
            },
            other => DeviceError::DeviceReported {
                device: self.name.clone(),
                code: 0,
                message: other.to_string(),
            },
        }
    }
}

impl FiducialTracker for AprilTagTracker {
    fn board_pose(&mut self, frame: &Frame) -> DeviceResult<Option<BoardPose>> {
        let estimate = self.estimate(frame).map_err(|e| self.device_error(e))?;
        Ok(estimate.map(|e| BoardPose {
            world_from_board: self.world_from_camera * e.camera_from_board,
            residual_px: e.residual_rms_px,
            tags_seen: e.tags_used(),
        }))
    }
}
