//! The twin-like board images `vilcap bench drivers` measures the tracker on.
//!
//! A board of 4 × 3 tag36h11 tags of 40 mm (gaps of 10 mm, two cells of white paper
//! around) is seen by a 1024 × 768 camera with f ≈ 1100 px and a barrel lens with some
//! decentring, its centre 0.5 m ahead and up to 40 × 30 mm off the axis, tilted
//! independently about the board's x and y axes over ±40° and turned anywhere in its
//! plane; each pose's draws come from `splitmix64` of the seed and the pose's index.
//! Each image is the twin's (`vilcap_apriltag::twin_board` over `vilcap_twin::target`):
//! every pixel's corners through the inverted lens onto the board's plane, the printed
//! cells box-filtered exactly, the optics' PSF (σ 0.5 px) and vignetting (20 % at the
//! corners, the rig file's defaults), then the reference 12-bit sensor with photon, dark
//! and read noise on.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vilcap_api::Frame;
use vilcap_apriltag::twin_board::TwinBoardCamera;
use vilcap_apriltag::Board;
use vilcap_scene::calibration::CameraIntrinsics;
use vilcap_twin::hash::{splitmix64, unit_from_hash};

pub const DISTANCE_M: f64 = 0.5;
pub const TILT_MAX_DEG: f64 = 40.0;
/// How far the board's centre is off the optical axis at most, x and y.
pub const OFF_AXIS_MAX_M: [f64; 2] = [0.04, 0.03];

pub fn board() -> Board {
    Board { rows: 3, cols: 4, tag_size_m: 0.04, tag_spacing_m: 0.01, first_id: 0 }
}

pub struct BoardScene {
    pub board: Board,
    camera: TwinBoardCamera,
    seed: u64,
}

impl BoardScene {
    pub fn new(seed: u64, threads: usize) -> Result<BoardScene, String> {
        let board = board();
        let camera = TwinBoardCamera::new(&board, threads).map_err(|e| e.to_string())?;
        Ok(BoardScene { board, camera, seed })
    }

    /// The camera's calibration, as exact as the twin's: the tracker is given the truth.
    pub fn intrinsics(&self) -> &CameraIntrinsics {
        &self.camera.intrinsics
    }

    /// The board's centre (of its black squares) in the board frame.
    pub fn centre_m(&self) -> Point3<f64> {
        let [w, h] = self.board.extent_m();
        Point3::new(w / 2.0, h / 2.0, 0.0)
    }

    /// Pose `k` of the sequence: `p_camera = camera_from_board · p_board`.
    pub fn pose(&self, k: usize) -> Isometry3<f64> {
        let draw = |c: u64| 2.0 * unit_from_hash(splitmix64(self.seed ^ splitmix64(8 * k as u64 + c))) - 1.0;
        let tilt = TILT_MAX_DEG.to_radians();
        let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt * draw(0))
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt * draw(1))
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI * draw(2));
        let centre = Translation3::new(OFF_AXIS_MAX_M[0] * draw(3), OFF_AXIS_MAX_M[1] * draw(4), DISTANCE_M);
        Isometry3::from_parts(centre, r) * Isometry3::translation(-self.centre_m().x, -self.centre_m().y, 0.0)
    }

    /// The frame the camera delivers of the board at `camera_from_board` (exposure `k`).
    pub fn frame(&self, camera_from_board: &Isometry3<f64>, k: usize) -> Result<Frame, String> {
        self.camera.frame(camera_from_board, splitmix64(self.seed.wrapping_add(k as u64)), k as u64).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The poses are the seed's alone, tilted within ±40° about both board axes, and every
    /// tag corner of every pose lands well inside the image (a miss is the tracker's).
    #[test]
    fn poses_are_seeded_tilted_within_bounds_and_in_view() {
        let scene = BoardScene::new(7, 1).unwrap();
        assert_eq!(scene.pose(3), BoardScene::new(7, 1).unwrap().pose(3));
        assert_ne!(scene.pose(3), BoardScene::new(8, 1).unwrap().pose(3));
        let k = scene.intrinsics();
        let (mut max_tilt_x, mut max_tilt_y) = (0.0f64, 0.0f64);
        for i in 0..crate::bench::drivers::BOARD_POSES {
            let pose = scene.pose(i);
            // Tilts: the board normal's angle in the camera's x–z and y–z planes bound them.
            let n = pose.rotation * Vector3::z();
            max_tilt_x = max_tilt_x.max(n.y.atan2(n.z).abs().to_degrees());
            max_tilt_y = max_tilt_y.max(n.x.atan2(n.z).abs().to_degrees());
            assert!(((pose * scene.centre_m()).z - DISTANCE_M).abs() < 1e-12);
            for id in scene.board.tag_ids() {
                for c in scene.board.tag_corners_m(id).unwrap() {
                    let p = k.project(&(pose * c)).unwrap();
                    assert!(p.x > 20.0 && p.x < 1003.0 && p.y > 20.0 && p.y < 747.0, "pose {i}, tag {id}: {p:?}");
                }
            }
        }
        assert!(max_tilt_x > 25.0 && max_tilt_y > 25.0, "the draws span the range: {max_tilt_x}° {max_tilt_y}°");
        assert!(max_tilt_x < 55.0 && max_tilt_y < 55.0);
    }
}
