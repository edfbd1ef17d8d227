//! The board's pose from the corners of all the tags seen, with the camera's intrinsics
//! and lens distortion: OpenCV's IPPE (planar PnP) on every corner for a first pose,
//! refined by Levenberg–Marquardt (`solvePnPRefineLM`) over all of them, then the
//! reprojection residuals. A tag that does not fit (a wrong decode, a corner caught on
//! something else) is dropped, worst first, and the fit redone.
//!
//! Corners are in OpenCV's pixel convention (the centre of the top-left pixel is
//! (0, 0)), as `CameraIntrinsics` has it; `corners.rs` turns detections into that.

use crate::board::Board;
use crate::cv::{isometry_from_rt, points2, points3, CvCamera};
use crate::error::AprilTagError;
use nalgebra::{Isometry3, Point3};
use opencv::calib3d;
use opencv::core::{Mat, Point2d, TermCriteria, Vector};
use vilcap_scene::calibration::CameraIntrinsics;

/// One tag's four outer corners in an image, OpenCV pixel convention, in the order of
/// [`Board::tag_corners_m`] (libapriltag's detection order).
#[derive(Debug, Clone, PartialEq)]
pub struct TagObservation {
    pub id: u32,
    pub corners_px: [[f64; 2]; 4],
}

#[derive(Debug, Clone, PartialEq)]
pub struct PoseConfig {
    /// Fewer distinct board tags than this give no pose (`None`). One tag alone is
    /// ambiguous under noise (IPPE's two solutions come close), and a board pose is meant
    /// to rest on many; the default is 3.
    pub min_tags: usize,
    /// After a fit, a tag whose RMS corner residual is above this (pixels) is dropped and
    /// the fit redone, while at least `min_tags` remain.
    pub outlier_tag_rms_px: f64,
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: u32,
}

impl Default for PoseConfig {
    fn default() -> Self {
        PoseConfig {
            min_tags: 3,
            outlier_tag_rms_px: 2.0,
            max_iterations: 100,
        }
    }
}

impl PoseConfig {
    fn validate(&self) -> Result<(), AprilTagError> {
        let bad = |field, reason| Err(AprilTagError::InvalidPoseConfig { field, reason });
        if self.min_tags == 0 {
            return bad("min_tags", "must be at least 1 (four corners)");
        }
        if !(self.outlier_tag_rms_px.is_finite() && self.outlier_tag_rms_px > 0.0) {
            return bad("outlier_tag_rms_px", "must be positive and finite");
        }
        if !(1..=10_000).contains(&self.max_iterations) {
            return bad("max_iterations", "must be in 1..=10000");
        }
        Ok(())
    }
}

/// A board pose and how well it fits.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardPoseEstimate {
    /// `p_camera = camera_from_board · p_board` (the board frame of [`Board`]).
    pub camera_from_board: Isometry3<f64>,
    /// RMS over the corners used of the distance between each corner and its
    /// reprojection, pixels.
    pub residual_rms_px: f64,
    pub residual_max_px: f64,
    /// The tags the pose rests on, ascending.
    pub tag_ids: Vec<u32>,
    /// Tags seen but dropped as not fitting, in the order they were dropped.
    pub rejected_tag_ids: Vec<u32>,
}

impl BoardPoseEstimate {
    pub fn tags_used(&self) -> usize {
        self.tag_ids.len()
    }
}

/// A board and a calibrated camera, ready to solve poses.
pub struct PoseSolver {
    board: Board,
    camera: CvCamera,
    config: PoseConfig,
}

impl PoseSolver {
    pub fn new(board: &Board, intrinsics: &CameraIntrinsics, config: &PoseConfig) -> Result<PoseSolver, AprilTagError> {
        board.validate()?;
        config.validate()?;
        Ok(PoseSolver {
            board: board.clone(),
            camera: CvCamera::new(intrinsics)?,
            config: config.clone(),
        })
    }

    pub fn board(&self) -> &Board {
        &self.board
    }

    /// The pose from `observations`, or `None` when fewer than `min_tags` distinct tags
    /// of the board are among them (tags of other boards are ignored; a tag seen twice
    /// is ambiguous and ignored) or the fit leaves the board behind the camera.
    pub fn solve(&self, observations: &[TagObservation]) -> Result<Option<BoardPoseEstimate>, AprilTagError> {
        let mut tags = self.usable(observations);
        if tags.len() < self.config.min_tags {
            return Ok(None);
        }
        let mut rejected = Vec::new();
        loop {
            let Some(fit) = self.fit(&tags)? else { return Ok(None) };
            let worst = fit
                .tag_rms_px
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(k, rms)| (k, *rms));
            match worst {
                Some((k, rms)) if rms > self.config.outlier_tag_rms_px && tags.len() > self.config.min_tags => {
                    rejected.push(tags.remove(k).id);
                }
                _ => {
                    return Ok(Some(BoardPoseEstimate {
                        camera_from_board: fit.camera_from_board,
                        residual_rms_px: fit.rms_px,
                        residual_max_px: fit.max_px,
                        tag_ids: tags.iter().map(|t| t.id).collect(),
                        rejected_tag_ids: rejected,
                    }))
                }
            }
        }
    }

    /// The board's tags among `observations`, each seen once, ascending by id.
    fn usable<'a>(&self, observations: &'a [TagObservation]) -> Vec<&'a TagObservation> {
        let mut tags: Vec<&TagObservation> = observations
            .iter()
            .filter(|o| self.board.tag_position(o.id).is_some())
            .filter(|o| o.corners_px.iter().flatten().all(|v| v.is_finite()))
            .collect();
        tags.sort_by_key(|o| o.id);
        let ids: Vec<u32> = tags.iter().map(|t| t.id).collect();
        tags.retain(|t| ids.iter().filter(|id| **id == t.id).count() == 1);
        tags
    }

    fn fit(&self, tags: &[&TagObservation]) -> Result<Option<Fit>, AprilTagError> {
        let mut object: Vec<Point3<f64>> = Vec::with_capacity(4 * tags.len());
        let mut image: Vec<[f64; 2]> = Vec::with_capacity(4 * tags.len());
        for t in tags {
            object.extend(self.board.tag_corners_m(t.id)?);
            image.extend(t.corners_px);
        }
        let (object_cv, image_cv) = (points3(&object), points2(&image));
        let cam = &self.camera;
        let (mut rvec, mut tvec) = (Mat::default(), Mat::default());
        let found = calib3d::solve_pnp(&object_cv, &image_cv, &cam.camera_matrix, &cam.distortion, &mut rvec, &mut tvec, false, calib3d::SOLVEPNP_IPPE)
            .map_err(AprilTagError::opencv("solvePnP"))?;
        if !found {
            return Ok(None);
        }
        let criteria = TermCriteria::new(
            opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS,
            self.config.max_iterations as i32,
            f64::EPSILON,
        )
        .map_err(AprilTagError::opencv("TermCriteria"))?;
        calib3d::solve_pnp_refine_lm(&object_cv, &image_cv, &cam.camera_matrix, &cam.distortion, &mut rvec, &mut tvec, criteria)
            .map_err(AprilTagError::opencv("solvePnPRefineLM"))?;
        let camera_from_board = isometry_from_rt(&rvec, &tvec)?;
        let in_front = |p: &Point3<f64>| (camera_from_board * p).z > 0.0;
        if !object.iter().all(in_front) {
            return Ok(None);
        }
        let mut projected: Vector<Point2d> = Vector::new();
        calib3d::project_points_def(&object_cv, &rvec, &tvec, &cam.camera_matrix, &cam.distortion, &mut projected)
            .map_err(AprilTagError::opencv("projectPoints"))?;
        let errors_px: Vec<f64> = projected
            .iter()
            .zip(&image)
            .map(|(p, q)| ((p.x - q[0]).powi(2) + (p.y - q[1]).powi(2)).sqrt())
            .collect();
        let rms = |e: &[f64]| (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
        Ok(Some(Fit {
            camera_from_board,
            rms_px: rms(&errors_px),
            max_px: errors_px.iter().copied().fold(0.0, f64::max),
            tag_rms_px: errors_px.chunks(4).map(rms).collect(),
        }))
    }
}

struct Fit {
    camera_from_board: Isometry3<f64>,
    rms_px: f64,
    max_px: f64,
    tag_rms_px: Vec<f64>,
}

/// One-off: the pose of `board` from `observations` seen by a camera with `intrinsics`
/// (see [`PoseSolver::solve`]).
pub fn estimate_board_pose(
    board: &Board,
    observations: &[TagObservation],
    intrinsics: &CameraIntrinsics,
    config: &PoseConfig,
) -> Result<Option<BoardPoseEstimate>, AprilTagError> {
    PoseSolver::new(board, intrinsics, config)?.solve(observations)
}
