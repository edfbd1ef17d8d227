//! The drivers' figures: the board pose from AprilTag (`vilcap_apriltag::AprilTagTracker`
//! through the API's `FiducialTracker`) on twin-like images (`drivers_board`), against
//! the poses they were rendered at.
//!
//! Rotation error: the angle of `R_est · R_trueᵀ`. Translation error: the distance
//! between the estimated and the true position of the **board's centre** (the middle of
//! its black squares) in the camera frame; the board origin (a corner of tag 0) would
//! add the rotation error times a 0.12 m lever. A pose the tracker does not find counts
//! in `board_pose_missed_poses`, not in the errors.
//!
//! `frame_code_effect_over_noise` (`drivers_code`): what the frame code's light changes
//! in the twin camera's image outside the witness card, over the pixel's noise.

use crate::bench::drivers_board::BoardScene;
use crate::bench::figure::{Bound, Figure, Kind};
use vilcap_api::FiducialTracker;
use vilcap_apriltag::{AprilTagTracker, TrackerConfig};

/// Poses measured (the issue asks for at least 30).
pub const BOARD_POSES: usize = 36;
pub const BOARD_SEED: u64 = 2024;

#[derive(Debug, Clone, PartialEq)]
pub struct BoardPoseCheck {
    pub poses: usize,
    pub missed: usize,
    pub rotation_rms_deg: f64,
    pub rotation_max_deg: f64,
    pub translation_rms_mm: f64,
    pub translation_max_mm: f64,
    /// RMS over the poses of the tracker's own corner residual.
    pub residual_rms_px: f64,
}

/// Renders `poses` poses and tracks each.
pub fn board_pose_check(poses: usize, seed: u64) -> Result<BoardPoseCheck, String> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let scene = BoardScene::new(seed, threads)?;
    // The camera is the rig's origin, so the tracker's world_from_board is camera_from_board.
    let mut tracker = AprilTagTracker::new("bench-tracker", &scene.board, scene.intrinsics(), &TrackerConfig::default()).map_err(|e| e.to_string())?;
    let centre = scene.centre_m();
    let (mut rot2, mut t2, mut res2) = (0.0, 0.0, 0.0);
    let (mut rot_max, mut t_max, mut found, mut missed) = (0.0f64, 0.0f64, 0usize, 0usize);
    for k in 0..poses {
        let truth = scene.pose(k);
        let frame = scene.frame(&truth, k)?;
        let Some(est) = tracker.board_pose(&frame).map_err(|e| e.to_string())? else {
            missed += 1;
            continue;
        };
        let rot_deg = (est.world_from_board.rotation * truth.rotation.inverse()).angle().to_degrees();
        let t_mm = (est.world_from_board * centre - truth * centre).norm() * 1e3;
        rot2 += rot_deg * rot_deg;
        t2 += t_mm * t_mm;
        res2 += est.residual_px * est.residual_px;
        rot_max = rot_max.max(rot_deg);
        t_max = t_max.max(t_mm);
        found += 1;
    }
    if found == 0 {
        return Err(format!("the tracker found none of the {poses} board poses"));
    }
    let rms = |s: f64| (s / found as f64).sqrt();
    Ok(BoardPoseCheck {
        poses,
        missed,
        rotation_rms_deg: rms(rot2),
        rotation_max_deg: rot_max,
        translation_rms_mm: rms(t2),
        translation_max_mm: t_max,
        residual_rms_px: rms(res2),
    })
}

pub fn figures(accuracy: bool, _timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if accuracy {
        let c = board_pose_check(BOARD_POSES, BOARD_SEED)?;
        out.push(Figure::new("board_pose_rotation_rms_deg", c.rotation_rms_deg, "deg", Bound::AtMost(0.1), Kind::Accuracy));
        out.push(Figure::new("board_pose_translation_rms_mm", c.translation_rms_mm, "mm", Bound::AtMost(1.0), Kind::Accuracy));
        out.push(Figure::new("board_pose_rotation_max_deg", c.rotation_max_deg, "deg", Bound::Reported, Kind::Accuracy));
        out.push(Figure::new("board_pose_translation_max_mm", c.translation_max_mm, "mm", Bound::Reported, Kind::Accuracy));
        out.push(Figure::new("board_pose_missed_poses", c.missed as f64, "poses", Bound::AtMost(0.0), Kind::Accuracy));
        out.push(Figure::new("board_pose_residual_rms_px", c.residual_rms_px, "px", Bound::Reported, Kind::Accuracy));
        let code = crate::bench::drivers_code::frame_code_effect()?;
        out.push(Figure::new("frame_code_effect_over_noise", code.effect_over_noise_sigma, "sigma", Bound::AtMost(0.2), Kind::Accuracy));
    }
    Ok(out)
}
