//! Twin-like images of a board: the twin's lens (with distortion), an exact box filter,
//! its PSF, and its sensor with noise on (`vilcap_twin::target`).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use vilcap_api::{ClockTime, Frame};
use vilcap_apriltag::{Board, RenderScale, BLACK};
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};
use vilcap_twin::sensor::{FrameStamp, SensorModel};
use vilcap_twin::target::{render_target, LensMap, TargetRenderOptions, TargetShot, TargetTexture};

pub const BLACK_REFLECTANCE: f64 = 0.05;
pub const WHITE_REFLECTANCE: f64 = 0.85;
pub const BACKGROUND_REFLECTANCE: f64 = 0.25;

/// 1024 × 768, f ≈ 1100 px, a barrel lens with some decentring.
pub fn intrinsics() -> CameraIntrinsics {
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

pub struct TwinBoardCamera {
    pub intrinsics: CameraIntrinsics,
    pub lens: LensMap,
    pub texture: TargetTexture,
    pub render: TargetRenderOptions,
    pub shot: TargetShot,
}

/// The board as the twin's texture: one texel per cell, two cells of white paper around.
pub fn board_texture(board: &Board) -> TargetTexture {
    let scale = RenderScale::per_cell(board, 1, 2).unwrap();
    let img = board.render(&scale).unwrap();
    TargetTexture {
        width_texels: img.width,
        height_texels: img.height,
        reflectance: img.pixels.iter().map(|p| if *p == BLACK { BLACK_REFLECTANCE } else { WHITE_REFLECTANCE }).collect(),
        texel_size_m: board.cell_size_m().unwrap(),
        origin_m: [-scale.margin_m, -scale.margin_m],
        background_reflectance: BACKGROUND_REFLECTANCE,
    }
}

pub fn twin_board_camera(board: &Board) -> TwinBoardCamera {
    let intrinsics = intrinsics();
    TwinBoardCamera {
        lens: LensMap::new(&intrinsics).unwrap(),
        intrinsics,
        texture: board_texture(board),
        // The rig file's default optics: PSF σ 0.5 px, 20 % vignetting at the corners.
        render: TargetRenderOptions { psf_sigma_px: 0.5, threads: 2 },
        shot: TargetShot {
            sensor: SensorModel::reference(),
            exposure_secs: 0.01,
            // White paper at the centre: 0.6 × 0.01 s × 1.5e6 × 0.85 ≈ 7650 e of 10 000.
            white_photons_per_sec: 1.5e6,
            vignetting_at_corner: 0.2,
            seed: 0,
            threads: 2,
        },
    }
}

impl TwinBoardCamera {
    pub fn frame(&self, camera_from_board: &Isometry3<f64>, seed: u64) -> Frame {
        let reflectance = render_target(&self.intrinsics, &self.lens, camera_from_board, &self.texture, &self.render).unwrap();
        let stamp = FrameStamp { camera: "twin".into(), sequence_number: seed, exposure_start: ClockTime::ZERO, received: ClockTime::ZERO, device_timestamp_secs: None };
        TargetShot { seed, ..self.shot.clone() }.frame(&reflectance, stamp).unwrap()
    }
}

/// The board's centre at `centre_m` in the camera frame, tilted about the board's x and
/// y axes (degrees) after turning `roll_deg` in its plane.
pub fn camera_from_board(board: &Board, centre_m: [f64; 3], tilt_x_deg: f64, tilt_y_deg: f64, roll_deg: f64) -> Isometry3<f64> {
    let [w, h] = board.extent_m();
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt_x_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt_y_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll_deg.to_radians());
    Isometry3::from_parts(Translation3::new(centre_m[0], centre_m[1], centre_m[2]), r) * Isometry3::translation(-w / 2.0, -h / 2.0, 0.0)
}

/// Rotation (degrees) and translation of the board origin (mm) between two poses.
pub fn pose_errors(est: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    let rot = (est.rotation * truth.rotation.inverse()).angle().to_degrees();
    let t = (est.translation.vector - truth.translation.vector).norm() * 1e3;
    (rot, t)
}
