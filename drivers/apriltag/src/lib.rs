//! Bindings to Debian's libapriltag (bindgen), tag36h11 detection, tag images and
//! board descriptions.
//!
//! - [`Detector`] finds tag36h11 tags in a [`GrayImage`].
//! - [`tag_bitmap`] renders one tag as cells, exactly as libapriltag does.
//! - [`Board`] describes a grid of tags, gives its 3-D corner points and renders it.
//! - [`PoseSolver`] gives the board's pose from the corners of all its tags seen, with
//!   the camera's intrinsics and distortion (OpenCV: IPPE, then Levenberg–Marquardt);
//!   [`tag_observations`] turns detections into those corners (pixel convention, the
//!   detector's bias, `cornerSubPix`).
//! - [`AprilTagTracker`] is the API's `FiducialTracker`: frame → grey → tags → pose.
//! - `twin_board` (feature `twin`): the board printed as the twin's target texture, and
//!   the camera the board-pose tests and figures see it with.
//!
//! libapriltag's own per-tag pose code is not used: Debian's library hides the `matd_*`
//! symbols it needs, and the board pose is solved from many tags at once.

mod bitmap;
mod board;
mod board_file;
mod board_render;
mod corners;
mod cv;
mod detector;
mod error;
mod family;
mod ffi;
mod frame_gray;
mod gray;
mod image_u8;
mod pose;
mod tracker;
#[cfg(feature = "twin")]
pub mod twin_board;
mod zarray;

#[cfg(test)]
mod pose_tests;

pub use bitmap::{tag36h11_ncodes, tag_bitmap, TagBitmap, BLACK, WHITE};
pub use board::Board;
pub use board_render::{RenderScale, MAX_RENDER_PIXELS};
pub use detector::{Detection, Detector, DetectorConfig, MIN_SIDE_PX};
pub use error::AprilTagError;
pub use corners::{tag_observations, CornerRefinement, DETECTOR_CORNER_BIAS_PX};
pub use frame_gray::{frame_to_gray, WHITE_GREY, WHITE_PERCENTILE};
pub use gray::GrayImage;
pub use pose::{estimate_board_pose, BoardPoseEstimate, PoseConfig, PoseSolver, TagObservation};
pub use tracker::{AprilTagTracker, TrackerConfig};
