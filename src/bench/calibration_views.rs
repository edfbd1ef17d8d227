//! The board views `vilcap bench calibration` calibrates the twin's camera from.
//!
//! A board of 6 × 5 tag36h11 tags of 40 mm (gaps of 10 mm; the drivers' 4 × 3 board
//! leaves the principal point uncertain by more than its bound: too little perspective
//! and too few corners per view) before the twin's pose camera (1024 × 768, f = 1100 px, the real lens, PSF, vignetting and sensor noise).
//! Distortion is only learnt where corners fall, so the views are spread over the image
//! on purpose: view `k` aims the board's centre at a pixel drawn in cell `k mod 9` of a
//! 3 × 3 split of the image, at a distance drawn from 0.3–0.7 m, tilted about the
//! board's x and y axes by up to ±45° each and turned anywhere in its plane. A draw whose
//! 120 tag corners do not all land at least `MARGIN_PX` inside the image (through the true
//! model, `CameraIntrinsics::project`) is redrawn; near the image's corners only the
//! farther, smaller boards fit, which is what reaches them. Every draw is
//! `splitmix64` of the seed, the view and the attempt, so the views are the seed's alone.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vilcap_api::{ClockTime, Frame};
use vilcap_apriltag::twin_board::{board_texture, TwinBoardCamera};
use vilcap_apriltag::{frame_to_gray, tag_observations, Board, CornerRefinement, Detector, DetectorConfig, GrayImage, TagObservation};
use vilcap_scene::calibration::CameraIntrinsics;
use vilcap_twin::hash::{splitmix64, unit_from_hash};
use vilcap_twin::sensor::{FrameStamp, SensorModel};
use vilcap_twin::target::{render_target, LensMap, TargetRenderOptions, TargetShot, TargetTexture};

pub const DISTANCE_M: [f64; 2] = [0.3, 0.7];
pub const TILT_MAX_DEG: f64 = 45.0;
/// How far inside the image every tag corner must land, pixels.
pub const MARGIN_PX: f64 = 12.0;
/// Draws per view before giving up (a few tens are needed at the image's corners).
const MAX_ATTEMPTS: u64 = 20_000;

pub fn board() -> Board {
    Board { rows: 5, cols: 6, tag_size_m: 0.04, tag_spacing_m: 0.01, first_id: 0 }
}

/// Pose of view `k`: `p_camera = camera_from_board · p_board`; `None` when no draw of
/// `MAX_ATTEMPTS` fits in the image.
pub fn view_pose(board: &Board, truth: &CameraIntrinsics, seed: u64, k: usize) -> Option<Isometry3<f64>> {
    let [w, h] = board.extent_m();
    let (width, height) = (f64::from(truth.image_width_px), f64::from(truth.image_height_px));
    let cell = k % 9;
    let corners: Vec<Point3<f64>> = board.tag_ids().flat_map(|id| board.tag_corners_m(id).unwrap_or([Point3::origin(); 4])).collect();
    (0..MAX_ATTEMPTS).find_map(|attempt| {
        let draw = |c: u64| unit_from_hash(splitmix64(seed ^ splitmix64(((k as u64) << 40) ^ (attempt << 4) ^ c)));
        let u = width * ((cell % 3) as f64 + draw(0)) / 3.0;
        let v = height * ((cell / 3) as f64 + draw(1)) / 3.0;
        let z = DISTANCE_M[0] + (DISTANCE_M[1] - DISTANCE_M[0]) * draw(2);
        let tilt = TILT_MAX_DEG.to_radians();
        let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt * (2.0 * draw(3) - 1.0))
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt * (2.0 * draw(4) - 1.0))
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI * (2.0 * draw(5) - 1.0));
        let centre = Translation3::new(z * (u - truth.cx_px) / truth.fx_px, z * (v - truth.cy_px) / truth.fy_px, z);
        let pose = Isometry3::from_parts(centre, r) * Isometry3::translation(-w / 2.0, -h / 2.0, 0.0);
        let inside = |p: &Point3<f64>| {
            truth.project(&(pose * p)).is_some_and(|q| q.x >= MARGIN_PX && q.x <= width - 1.0 - MARGIN_PX && q.y >= MARGIN_PX && q.y <= height - 1.0 - MARGIN_PX)
        };
        corners.iter().all(inside).then_some(pose)
    })
}

/// A camera to show the board to, other than the board-pose figures' one: its true model
/// (the lens the images are rendered through), its sensor and optics, and the shot. The
/// calibration wizard builds one from a rig file's camera and its `[world]` optics.
#[derive(Debug, Clone)]
pub struct BoardCameraModel {
    pub intrinsics: CameraIntrinsics,
    pub sensor: SensorModel,
    pub psf_sigma_px: f64,
    pub vignetting_at_corner: f64,
    pub exposure_secs: f64,
    /// Photons per second on a photosite at the image centre that sees reflectance 1.
    pub white_photons_per_sec: f64,
}

impl BoardCameraModel {
    /// The rig's camera `camera` as the twin simulates it (its `[[cameras]]` size and
    /// exposure range, the `[simulation]` sensor, the `[world.cameras.<name>]` lens, PSF
    /// and vignetting), exposed `exposure_secs` (clamped to the camera's range) with
    /// white paper (`white_reflectance`) at the image centre at `white_fraction` of the
    /// camera's capacity.
    pub fn from_rig(rig: &vilcap_scene::LoadedRig, camera: &str, exposure_secs: f64, white_reflectance: f64, white_fraction: f64) -> Result<BoardCameraModel, String> {
        let file = &rig.rig;
        let index = file.cameras.iter().position(|c| c.name == camera).ok_or_else(|| format!("rig {} has no camera `{camera}`", file.name))?;
        let spec = &file.cameras[index];
        let physics = file.simulation.as_ref().ok_or_else(|| format!("rig {}: no [simulation], so the twin has no sensor for camera `{camera}`", file.name))?;
        let sensor = vilcap_twin::devices::TwinCameraConfig::from_rig(spec, physics, index, 0)?.sensor;
        let optics = rig
            .world
            .as_ref()
            .and_then(|w| w.spec.cameras.get(&spec.name))
            .ok_or_else(|| format!("rig {}: no [world.cameras.{camera}], so the twin has no lens to show a target through", file.name))?;
        let (w, h) = (spec.width_px, spec.height_px);
        let k = optics.intrinsics(w, h);
        // The rig file's pixel centres are at integer + ½, OpenCV's (and the calibration's) at integers.
        let intrinsics = CameraIntrinsics {
            format_version: vilcap_scene::calibration::INTRINSICS_FORMAT_VERSION,
            image_width_px: w,
            image_height_px: h,
            fx_px: k.fx_px,
            fy_px: k.fy_px,
            cx_px: k.cx_px - 0.5,
            cy_px: k.cy_px - 0.5,
            distortion_model: vilcap_scene::calibration::DistortionModel::PlumbBob,
            distortion_coefficients: optics.distortion().to_vec(),
            camera_from_world: vilcap_scene::calibration::Pose::IDENTITY,
        };
        let exposure_secs = exposure_secs.clamp(spec.exposure_min_secs, spec.exposure_max_secs);
        let white_photons_per_sec = white_fraction * sensor.capacity_electrons() / (sensor.quantum_efficiency * exposure_secs * white_reflectance);
        Ok(BoardCameraModel {
            intrinsics,
            sensor,
            psf_sigma_px: optics.psf_sigma_px,
            vignetting_at_corner: optics.vignetting_corner_fraction,
            exposure_secs,
            white_photons_per_sec,
        })
    }
}

/// A [`BoardCameraModel`] ready to render: its lens solved, the board's print as a texture.
struct ModelCamera {
    intrinsics: CameraIntrinsics,
    lens: LensMap,
    texture: TargetTexture,
    render: TargetRenderOptions,
    shot: TargetShot,
}

/// The camera the views are rendered through.
enum ViewCamera {
    /// The board-pose figures' camera (`vilcap bench calibration`).
    Bench(Box<TwinBoardCamera>),
    Model(Box<ModelCamera>),
}

impl ViewCamera {
    fn intrinsics(&self) -> &CameraIntrinsics {
        match self {
            ViewCamera::Bench(c) => &c.intrinsics,
            ViewCamera::Model(c) => &c.intrinsics,
        }
    }

    fn frame(&self, pose: &Isometry3<f64>, seed: u64, sequence_number: u64) -> Result<Frame, String> {
        match self {
            ViewCamera::Bench(c) => c.frame(pose, seed, sequence_number).map_err(|e| e.to_string()),
            ViewCamera::Model(c) => {
                let reflectance = render_target(&c.intrinsics, &c.lens, pose, &c.texture, &c.render).map_err(|e| e.to_string())?;
                let stamp = FrameStamp { camera: "board-views".into(), sequence_number, exposure_start: ClockTime::ZERO, received: ClockTime::ZERO, device_timestamp_secs: None };
                TargetShot { seed, ..c.shot.clone() }.frame(&reflectance, stamp).map_err(|e| e.to_string())
            }
        }
    }
}

/// The twin's camera before the board, and a detector as the tracker sets it up.
pub struct CalibrationScene {
    pub board: Board,
    camera: ViewCamera,
    detector: Detector,
    seed: u64,
}

fn detector(threads: usize) -> Result<Detector, String> {
    let config = DetectorConfig { quad_decimate: 1.0, refine_edges: true, nthreads: threads.clamp(1, 256) as u32, ..DetectorConfig::default() };
    Detector::new(&config).map_err(|e| e.to_string())
}

impl CalibrationScene {
    /// The board-pose figures' camera (`vilcap_apriltag::twin_board`).
    pub fn new(seed: u64, threads: usize) -> Result<CalibrationScene, String> {
        let board = board();
        let camera = TwinBoardCamera::new(&board, threads).map_err(|e| e.to_string())?;
        Ok(CalibrationScene { board, camera: ViewCamera::Bench(Box::new(camera)), detector: detector(threads)?, seed })
    }

    /// Another camera (`model`), the same board and views.
    pub fn with_camera(model: &BoardCameraModel, seed: u64, threads: usize) -> Result<CalibrationScene, String> {
        let board = board();
        let lens = LensMap::new(&model.intrinsics).map_err(|e| e.to_string())?;
        let camera = ModelCamera {
            intrinsics: model.intrinsics.clone(),
            lens,
            texture: board_texture(&board).map_err(|e| e.to_string())?,
            render: TargetRenderOptions { psf_sigma_px: model.psf_sigma_px, threads },
            shot: TargetShot {
                sensor: model.sensor.clone(),
                exposure_secs: model.exposure_secs,
                white_photons_per_sec: model.white_photons_per_sec,
                vignetting_at_corner: model.vignetting_at_corner,
                seed: 0,
                threads,
            },
        };
        Ok(CalibrationScene { board, camera: ViewCamera::Model(Box::new(camera)), detector: detector(threads)?, seed })
    }

    /// The true model the images are rendered through.
    pub fn truth(&self) -> &CameraIntrinsics {
        self.camera.intrinsics()
    }

    pub fn pose(&self, k: usize) -> Result<Isometry3<f64>, String> {
        view_pose(&self.board, self.truth(), self.seed, k).ok_or_else(|| format!("view {k}: no board pose of {MAX_ATTEMPTS} draws fits in the image"))
    }

    /// View `k` rendered (its own noise), detected, and as corners in OpenCV's convention.
    pub fn observe(&mut self, k: usize) -> Result<Vec<TagObservation>, String> {
        Ok(self.observe_with_image(k)?.0)
    }

    /// [`observe`](Self::observe), with the grey image the detector read.
    pub fn observe_with_image(&mut self, k: usize) -> Result<(Vec<TagObservation>, GrayImage), String> {
        let pose = self.pose(k)?;
        let frame = self.camera.frame(&pose, splitmix64(self.seed.wrapping_add(k as u64)), k as u64)?;
        let gray = frame_to_gray(&frame).map_err(|e| e.to_string())?;
        let detections = self.detector.detect(&gray).map_err(|e| e.to_string())?;
        let cells_per_side = self.board.tag_size_m / self.board.cell_size_m().map_err(|e| e.to_string())?;
        let obs = tag_observations(&detections, &gray, &CornerRefinement::default(), cells_per_side).map_err(|e| e.to_string())?;
        Ok((obs, gray))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_apriltag::twin_board::pose_camera_intrinsics;

    /// The views are the seed's alone, within the distances and tilts, every corner well
    /// inside the image, and together they reach all nine cells and the image's corners.
    #[test]
    fn views_are_seeded_spread_and_in_view() {
        let (board, truth) = (board(), pose_camera_intrinsics());
        assert_eq!(view_pose(&board, &truth, 5, 3), view_pose(&board, &truth, 5, 3));
        assert_ne!(view_pose(&board, &truth, 5, 3), view_pose(&board, &truth, 6, 3));
        let centre = Point3::new(board.extent_m()[0] / 2.0, board.extent_m()[1] / 2.0, 0.0);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut max_tilt = 0.0f64;
        for k in 0..18 {
            let pose = view_pose(&board, &truth, 1288, k).unwrap_or_else(|| panic!("view {k}"));
            let z = (pose * centre).z;
            assert!(z >= DISTANCE_M[0] - 1e-12 && z <= DISTANCE_M[1] + 1e-12, "view {k}: {z} m");
            let n = pose.rotation * Vector3::z();
            let tilt = n.z.acos().to_degrees();
            // Two ±45° tilts leave the normal at most acos(cos²45°) = 60° off the axis.
            assert!(tilt <= 60.0 + 1e-9, "view {k}: {tilt}°");
            max_tilt = max_tilt.max(tilt);
            for id in board.tag_ids() {
                for c in board.tag_corners_m(id).unwrap() {
                    let p = truth.project(&(pose * c)).unwrap();
                    assert!(p.x >= MARGIN_PX && p.x <= 1023.0 - MARGIN_PX && p.y >= MARGIN_PX && p.y <= 767.0 - MARGIN_PX, "view {k}: {p:?}");
                    lo = [lo[0].min(p.x), lo[1].min(p.y)];
                    hi = [hi[0].max(p.x), hi[1].max(p.y)];
                }
            }
        }
        assert!(max_tilt > 30.0, "{max_tilt}°");
        assert!(lo[0] < 60.0 && lo[1] < 60.0 && hi[0] > 963.0 && hi[1] > 707.0, "{lo:?} {hi:?}");
    }
}
