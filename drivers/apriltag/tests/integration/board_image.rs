//! Twin images of a board (`vilcap_apriltag::twin_board`: the twin's lens with
//! distortion, an exact box filter, its PSF, and its sensor with noise on), and the poses
//! they are judged by.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use vilcap_api::Frame;
use vilcap_apriltag::twin_board::TwinBoardCamera;
use vilcap_apriltag::Board;

pub fn twin_board_camera(board: &Board) -> TwinBoardCamera {
    TwinBoardCamera::new(board, 2).unwrap()
}

/// The frame of the board at `camera_from_board`, noise from `seed`.
pub fn frame(cam: &TwinBoardCamera, camera_from_board: &Isometry3<f64>, seed: u64) -> Frame {
    cam.frame(camera_from_board, seed, seed).unwrap()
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
