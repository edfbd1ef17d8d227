//! The board as the digital twin sees it (feature `twin`): its print as a
//! `vilcap_twin::target` texture, and the camera of the board-pose figures — 1024 × 768,
//! f ≈ 1100 px, a barrel lens with some decentring, the rig file's default optics (PSF
//! σ 0.5 px, 20 % vignetting at the corners) and the reference 12-bit sensor with photon,
//! dark and read noise. One definition for this crate's tests and `vilcap bench drivers`.

use crate::bitmap::BLACK;
use crate::board::Board;
use crate::board_render::RenderScale;
use crate::error::AprilTagError;
use nalgebra::Isometry3;
use vilcap_api::{ClockTime, Frame};
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};
use vilcap_twin::sensor::{FrameStamp, SensorModel};
use vilcap_twin::target::{render_target, LensMap, TargetRenderOptions, TargetShot, TargetTexture};

/// Printed black, white paper, and what lies beyond the board's paper.
pub const BLACK_REFLECTANCE: f64 = 0.05;
pub const WHITE_REFLECTANCE: f64 = 0.85;
pub const BACKGROUND_REFLECTANCE: f64 = 0.25;
/// White paper around the black squares, in cells.
pub const MARGIN_CELLS: u32 = 2;

/// The camera's calibration, as exact as the twin's (a tracker given it is given the
/// truth).
pub fn pose_camera_intrinsics() -> CameraIntrinsics {
    CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: 1024,
        image_height_px: 768,
        fx_px: 1100.0,
        fy_px: 1100.0,
        cx_px: 514.2,
        cy_px: 381.9,
        distortion_model: DistortionModel::PlumbBob,
        distortion_coefficients: vec![-0.12, 0.09, 3e-4, -2e-4, -0.02],
        camera_from_world: Pose::IDENTITY,
    }
}

/// The printed board as the twin's texture: one texel per cell, so every edge is a texel
/// edge (spacing and margin are whole cells).
pub fn board_texture(board: &Board) -> Result<TargetTexture, AprilTagError> {
    let scale = RenderScale::per_cell(board, 1, MARGIN_CELLS)?;
    let img = board.render(&scale)?;
    Ok(TargetTexture {
        width_texels: img.width,
        height_texels: img.height,
        reflectance: img.pixels.iter().map(|p| if *p == BLACK { BLACK_REFLECTANCE } else { WHITE_REFLECTANCE }).collect(),
        texel_size_m: board.cell_size_m()?,
        origin_m: [-scale.margin_m, -scale.margin_m],
        background_reflectance: BACKGROUND_REFLECTANCE,
    })
}

/// A board in front of the pose camera.
pub struct TwinBoardCamera {
    pub intrinsics: CameraIntrinsics,
    lens: LensMap,
    texture: TargetTexture,
    render: TargetRenderOptions,
    shot: TargetShot,
}

impl TwinBoardCamera {
    /// `threads` renders and exposes in parallel; the images do not depend on it.
    pub fn new(board: &Board, threads: usize) -> Result<TwinBoardCamera, AprilTagError> {
        let intrinsics = pose_camera_intrinsics();
        let twin = |e: vilcap_twin::target::TargetError| AprilTagError::TwinRender { reason: e.to_string() };
        Ok(TwinBoardCamera {
            lens: LensMap::new(&intrinsics).map_err(twin)?,
            intrinsics,
            texture: board_texture(board)?,
            render: TargetRenderOptions { psf_sigma_px: 0.5, threads },
            shot: TargetShot {
                sensor: SensorModel::reference(),
                exposure_secs: 0.01,
                // White paper at the image centre: 0.6 × 0.01 s × 1.5e6 × 0.85 ≈ 7650 e
                // of the 10 000 e full well.
                white_photons_per_sec: 1.5e6,
                vignetting_at_corner: 0.2,
                seed: 0,
                threads,
            },
        })
    }

    /// The frame the camera delivers of the board at `camera_from_board`, its noise drawn
    /// from `seed`, numbered `sequence_number`.
    pub fn frame(&self, camera_from_board: &Isometry3<f64>, seed: u64, sequence_number: u64) -> Result<Frame, AprilTagError> {
        let twin = |e: vilcap_twin::target::TargetError| AprilTagError::TwinRender { reason: e.to_string() };
        let reflectance = render_target(&self.intrinsics, &self.lens, camera_from_board, &self.texture, &self.render).map_err(twin)?;
        let stamp = FrameStamp { camera: "twin".into(), sequence_number, exposure_start: ClockTime::ZERO, received: ClockTime::ZERO, device_timestamp_secs: None };
        TargetShot { seed, ..self.shot.clone() }.frame(&reflectance, stamp).map_err(twin)
    }
}
