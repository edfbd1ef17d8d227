//! Pan/tilt kinematics on the twin (issue #6): `vilcap_calibrate::calibrate_kinematics`
//! from encoder readings and tracked board poses, judged on held-out poses against the
//! board pose the twin really had.
//!
//! **The unit.** The FLIR twin is the twin rig's `[world.pan_tilt]`
//! (calibration/twin/rig.toml: tilt axis 50 mm below the board and 2 mm off the pan
//! axis, 0.1° from square, 0.0129° encoder steps, 0.05° backlash, 0.01° vibration) within
//! its `[pan_tilt]` limits. The twin's devices use only its kinematics, so what a unit
//! does beyond them is modelled here, per axis and pose, from the physics' own numbers:
//! every pose is approached from below (`backlash_approach_deg`), so the load trails the
//! motor by the whole backlash, as both protocol simulators have it; the motor comes to
//! rest anywhere within an encoder step of its goal (uniform), and the encoder reports
//! that angle rounded to its step; the exposure comes one `settle_secs` after the move,
//! when the vibration has decayed to `e⁻¹` of its amplitude, at a random phase. The true
//! board pose is `[world.pan_tilt]`'s kinematics at the load's angles. The Dynamixel twin
//! is the same mechanism with the X-series encoder (4096 positions a turn) and the
//! protocol simulator's backlash (`ServoConfig::backlash_steps`), over its ±90° pan.
//!
//! **Tracking.** The drivers bench's board (`drivers_board`, 4 × 3 tags of 40 mm) lies
//! on the tilt stage, centred on the board frame's origin and facing up; the pose camera
//! of that bench (1024 × 768, f ≈ 1100 px, its lens, PSF, vignetting and sensor noise)
//! looks down at it from `CAMERA_DISTANCE_M`, `CAMERA_OFF_VERTICAL_DEG` off the vertical.
//! Each training pose is rendered by the twin (`vilcap_twin::target`) and tracked by
//! `vilcap_apriltag::AprilTagTracker` (detector, corner refinement, `PoseSolver`); a pose
//! it does not find is left out and counted. The fit is in the camera's frame (the
//! camera's extrinsics are not needed to predict what it sees), the translation residual
//! at the board's centre.
//!
//! **Judged.** Held-out poses, drawn uniformly within the limits, need no image: their
//! encoder readings go through the fitted kinematics, and the predicted board pose is
//! compared with the true one (rotation angle; distance of the board's centre) — RMS
//! over the poses. The recovered non-orthogonality, pan direction and tilt-axis line are
//! compared with the truth after moving the fit into the rig and board frames (true
//! extrinsics; frames only, so gauge-free quantities).
//!
//! **Shared.** `twin_unit` (a rig's unit) and `measure_kinematics` (a grid of poses
//! rendered, tracked and fitted; the true pose only renders the images) are the
//! wizard's kinematics step too; `KinematicsMeasurement::rig_kinematics` is the fit in
//! the rig and board frames.

use crate::bench::drivers_board::BoardScene;
use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use crate::bench::figure::{Bound, Figure, Kind};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::time::Instant;
use vilcap_api::Frame;
use vilcap_apriltag::{AprilTagTracker, TrackerConfig};
use vilcap_calibrate::{calibrate_kinematics, canonical_kinematics, pose_residual, reframe_kinematics, KinematicsConfig, KinematicsFit, KinematicsObservation, PoseSigma};
use vilcap_scene::calibration::PanTiltKinematics;
use vilcap_scene::world::PanTiltPhysics;
use vilcap_scene::LoadedRig;
use vilcap_twin::hash::{splitmix64, unit_from_hash};

/// Training grid: pan × tilt readings, evenly over the limits.
pub const TRAINING_PAN_STEPS: usize = 9;
pub const TRAINING_TILT_STEPS: usize = 5;
/// Held-out poses (the issue asks for at least 50).
pub const HELDOUT_POSES: usize = 100;
pub const KINEMATICS_SEED: u64 = 606;
/// The pose camera's distance from the pan axis's point and its angle off the vertical.
pub const CAMERA_DISTANCE_M: f64 = 0.55;
pub const CAMERA_OFF_VERTICAL_DEG: f64 = 15.0;
/// The σ the fit weighs a tracked pose by: the size of the tracker's errors on this
/// board (`bench drivers`: ≈ 0.02° and ≈ 0.2 mm at the centre).
pub const TRACKED_SIGMA: PoseSigma = PoseSigma { rotation_rad: 3.5e-4, translation_m: 2e-4 };

/// A twin unit: its mechanics and the range the poses are drawn from.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinUnit {
    pub physics: PanTiltPhysics,
    pub pan_range_rad: [f64; 2],
    pub tilt_range_rad: [f64; 2],
}

impl TwinUnit {
    /// One axis at rest at `target_rad` after an approach from below: (encoder reading,
    /// true mechanical angle). `draws` are two uniform numbers in [0, 1).
    fn at_rest(&self, target_rad: f64, draws: [f64; 2]) -> (f64, f64) {
        let step = self.physics.encoder_step_rad();
        let motor = target_rad + step * (draws[0] - 0.5);
        let reading = if step > 0.0 { (motor / step).round() * step } else { motor };
        let vibration = self.physics.vibration_amplitude_rad() * (-1.0f64).exp() * (std::f64::consts::TAU * draws[1]).sin();
        (reading, motor - self.physics.backlash_rad() + vibration)
    }

    /// Both axes at rest at the targets: readings and true angles, from pose `k`'s draws.
    fn pose(&self, pan_target_rad: f64, tilt_target_rad: f64, seed: u64, k: u64) -> ([f64; 2], [f64; 2]) {
        let draw = |c: u64| unit_from_hash(splitmix64(seed ^ splitmix64((k << 8) ^ c)));
        let (pan_reading, pan_true) = self.at_rest(pan_target_rad, [draw(0), draw(1)]);
        let (tilt_reading, tilt_true) = self.at_rest(tilt_target_rad, [draw(2), draw(3)]);
        ([pan_reading, tilt_reading], [pan_true, tilt_true])
    }
}

/// The FLIR twin: the twin rig's `[world.pan_tilt]` within its `[pan_tilt]` limits.
pub fn flir_twin() -> Result<TwinUnit, String> {
    let rig = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    twin_unit(&rig)
}

/// A rig's unit on the twin: its `[world.pan_tilt]` within its `[pan_tilt]` limits.
pub fn twin_unit(rig: &LoadedRig) -> Result<TwinUnit, String> {
    let world = rig.world.as_ref().ok_or_else(|| format!("rig {} has no [world]: the twin has no unit to move", rig.rig.name))?;
    let limits = &rig.rig.pan_tilt;
    Ok(TwinUnit {
        physics: world.spec.pan_tilt.clone(),
        pan_range_rad: [limits.pan_min_deg.to_radians(), limits.pan_max_deg.to_radians()],
        tilt_range_rad: [limits.tilt_min_deg.to_radians(), limits.tilt_max_deg.to_radians()],
    })
}

/// The Dynamixel twin: the FLIR twin's mechanism with the X-series encoder and the
/// protocol simulator's backlash, pan over the simulator's ±90° position limits.
pub fn dynamixel_twin(flir: &TwinUnit) -> Result<TwinUnit, String> {
    let servo = vilcap_dynamixel::SimConfig::default().servos.first().cloned().ok_or("the Dynamixel simulator has no servo")?;
    let step_deg = 360.0 / vilcap_dynamixel::control_table::POSITIONS_PER_TURN;
    let middle = vilcap_dynamixel::control_table::POSITIONS_PER_TURN / 2.0;
    let pan_deg = [(f64::from(servo.min_position) - middle) * step_deg, (f64::from(servo.max_position) - middle) * step_deg];
    Ok(TwinUnit {
        physics: PanTiltPhysics { encoder_step_deg: step_deg, backlash_deg: servo.backlash_steps * step_deg, ..flir.physics.clone() },
        pan_range_rad: [pan_deg[0].max(flir.pan_range_rad[0].to_degrees()).to_radians(), pan_deg[1].min(flir.pan_range_rad[1].to_degrees()).to_radians()],
        tilt_range_rad: flir.tilt_range_rad,
    })
}

/// The pose camera in the rig frame: above the pan axis's point, tilted off the vertical
/// toward −y, looking at that point (OpenCV axes: x right, y down, z forward).
pub fn world_from_camera(physics: &PanTiltPhysics) -> Isometry3<f64> {
    let target = Vector3::from(physics.pan_axis_point_m) + Vector3::from(physics.board_origin_at_zero_m);
    let a = CAMERA_OFF_VERTICAL_DEG.to_radians();
    let position = target + Vector3::new(0.0, -a.sin(), a.cos()) * CAMERA_DISTANCE_M;
    let forward = (target - position).normalize();
    let right = forward.cross(&Vector3::z()).normalize();
    let down = forward.cross(&right);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, forward]));
    Isometry3::from_parts(Translation3::from(position), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// Where the tag board's frame `T` (origin at a corner of tag 0, z into the print) sits
/// in the board frame `B`: centred on `B`'s origin, the print facing `B`'s +z.
fn board_from_tag(scene: &BoardScene) -> Isometry3<f64> {
    let c = scene.centre_m();
    Isometry3::from_parts(Translation3::new(-c.x, c.y, 0.0), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

#[derive(Debug, Clone, PartialEq)]
pub struct KinematicsCheck {
    pub training_poses: usize,
    /// Training poses the tracker found no board in (left out of the fit).
    pub training_missed: usize,
    pub heldout_poses: usize,
    pub heldout_rotation_rms_rad: f64,
    pub heldout_rotation_max_rad: f64,
    pub heldout_centre_rms_m: f64,
    pub heldout_centre_max_m: f64,
    pub fit: KinematicsFit,
    pub non_orthogonality_rad: f64,
    pub true_non_orthogonality_rad: f64,
    pub pan_direction_error_rad: f64,
    /// Distance between the recovered and the true tilt-axis line's points closest to
    /// the board's origin (the lines' offset there).
    pub tilt_axis_point_error_m: f64,
    pub encoder_step_rad: f64,
    pub fit_secs: f64,
    pub render_track_secs: f64,
}

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn lerp(range: [f64; 2], u: f64) -> f64 {
    range[0] + (range[1] - range[0]) * u
}

/// The training poses tracked and fitted — nothing of the twin's truth. Shared by the
/// bench (`kinematics_check`) and the wizard.
pub struct KinematicsMeasurement {
    /// The grid's poses, pan × tilt.
    pub grid: [usize; 2],
    pub observations: Vec<KinematicsObservation>,
    /// Encoder readings (pan, tilt) of the poses the tracker found no board in.
    pub missed_readings_rad: Vec<[f64; 2]>,
    /// The fit, in the pose camera's frame and the tag board's (`T`).
    pub fit: KinematicsFit,
    /// The pose camera in the rig frame (its extrinsics, known).
    pub world_from_camera: Isometry3<f64>,
    /// The tag board's frame in the board frame `B` (how it is laid on the unit).
    pub board_from_tag: Isometry3<f64>,
    /// The tag board's centre in `T`.
    pub centre_m: Point3<f64>,
    /// The frame of the grid's middle pose.
    pub middle_frame: Option<Frame>,
    pub fit_secs: f64,
    pub render_track_secs: f64,
}

impl KinematicsMeasurement {
    /// The fit moved into the rig frame `W` and the board frame `B` (canonical form):
    /// what a calibration set's `pan_tilt` holds.
    pub fn rig_kinematics(&self) -> PanTiltKinematics {
        canonical_kinematics(&reframe_kinematics(&self.fit.kinematics, &self.world_from_camera, &self.board_from_tag.inverse()))
    }
}

/// The tracking board as the pose camera sees it at look `k`: the unit turned across the
/// middle of its pan range, a step per look, tilt at the middle (the wizard's live
/// preview before it measures).
pub fn kinematics_look(unit: &TwinUnit, k: usize, seed: u64, threads: usize) -> Result<Frame, String> {
    let scene = BoardScene::new(seed, threads.max(1))?;
    let camera_from_tag = true_camera_from_tag(unit, board_from_tag(&scene));
    let u = 0.5 + 0.25 * (0.9 * k as f64).sin();
    let (_, angles) = unit.pose(lerp(unit.pan_range_rad, u), lerp(unit.tilt_range_rad, 0.5), seed, k as u64);
    scene.frame(&camera_from_tag(angles), k)
}

/// The tag board's true pose in the pose camera at the unit's true angles: what the
/// twin renders the images with (nothing else uses it).
fn true_camera_from_tag(unit: &TwinUnit, board_from_tag: Isometry3<f64>) -> impl Fn([f64; 2]) -> Isometry3<f64> {
    let truth = unit.physics.kinematics();
    let camera_from_world = world_from_camera(&unit.physics).inverse();
    move |angles| camera_from_world * truth.world_from_board(angles[0], angles[1]) * board_from_tag
}

/// Renders and tracks a `pan_steps` × `tilt_steps` grid of `unit`'s poses evenly over
/// its limits (module doc) and fits the kinematics. Noise from `seed`; the results do
/// not depend on `threads`.
pub fn measure_kinematics(unit: &TwinUnit, pan_steps: usize, tilt_steps: usize, seed: u64, threads: usize) -> Result<KinematicsMeasurement, String> {
    if pan_steps < 2 || tilt_steps < 2 {
        return Err(format!("a {pan_steps} × {tilt_steps} grid of poses does not turn both axes"));
    }
    let scene = BoardScene::new(seed, threads.max(1))?;
    let mut tracker = AprilTagTracker::new("kinematics-bench-tracker", &scene.board, scene.intrinsics(), &TrackerConfig::default()).map_err(|e| e.to_string())?;
    let world_from_camera = world_from_camera(&unit.physics);
    let board_from_tag = board_from_tag(&scene);
    let centre = scene.centre_m();
    let camera_from_tag = true_camera_from_tag(unit, board_from_tag);

    let started = Instant::now();
    let mut observations = Vec::new();
    let mut missed_readings_rad = Vec::new();
    let mut middle_frame = None;
    let mut k = 0u64;
    for i in 0..pan_steps {
        for j in 0..tilt_steps {
            let pan = lerp(unit.pan_range_rad, i as f64 / (pan_steps - 1) as f64);
            let tilt = lerp(unit.tilt_range_rad, j as f64 / (tilt_steps - 1) as f64);
            let (reading, angles) = unit.pose(pan, tilt, seed, k);
            let frame = scene.frame(&camera_from_tag(angles), k as usize)?;
            k += 1;
            match tracker.estimate(&frame).map_err(|e| e.to_string())? {
                Some(est) => observations.push(KinematicsObservation::new(reading[0], reading[1], est.camera_from_board)),
                None => missed_readings_rad.push(reading),
            }
            if (i, j) == (pan_steps / 2, tilt_steps / 2) {
                middle_frame = Some(frame);
            }
        }
    }
    let render_track_secs = started.elapsed().as_secs_f64();
    let config = KinematicsConfig { sigma: TRACKED_SIGMA, board_point_m: centre.coords.into(), ..KinematicsConfig::default() };
    let started = Instant::now();
    let fit = calibrate_kinematics(&observations, &config).map_err(|e| e.to_string())?;
    let fit_secs = started.elapsed().as_secs_f64();
    Ok(KinematicsMeasurement { grid: [pan_steps, tilt_steps], observations, missed_readings_rad, fit, world_from_camera, board_from_tag, centre_m: centre, middle_frame, fit_secs, render_track_secs })
}

/// Renders and tracks the training grid of `unit`, fits, and judges the fit on
/// `heldout` poses.
pub fn kinematics_check(unit: &TwinUnit, heldout: usize, seed: u64) -> Result<KinematicsCheck, String> {
    let m = measure_kinematics(unit, TRAINING_PAN_STEPS, TRAINING_TILT_STEPS, seed, threads())?;
    let truth: PanTiltKinematics = unit.physics.kinematics();
    let world_from_camera = m.world_from_camera;
    let camera_from_world = world_from_camera.inverse();
    let board_from_tag = m.board_from_tag;
    let centre = m.centre_m;
    let camera_from_tag = |angles: [f64; 2]| camera_from_world * truth.world_from_board(angles[0], angles[1]) * board_from_tag;
    let fit = m.fit;

    let (mut rot2, mut centre2, mut rot_max, mut centre_max) = (0.0, 0.0, 0.0f64, 0.0f64);
    for h in 0..heldout as u64 {
        let draw = |c: u64| unit_from_hash(splitmix64(seed ^ 0x4E1D ^ splitmix64((h << 4) ^ c)));
        let (pan, tilt) = (lerp(unit.pan_range_rad, draw(0)), lerp(unit.tilt_range_rad, draw(1)));
        let (reading, angles) = unit.pose(pan, tilt, seed ^ 0x4E1D, h);
        let predicted = fit.kinematics.world_from_board(reading[0], reading[1]);
        let d = pose_residual(&predicted, &camera_from_tag(angles), &centre);
        rot2 += d.rotation_rad.powi(2);
        centre2 += d.translation_m.powi(2);
        rot_max = rot_max.max(d.rotation_rad);
        centre_max = centre_max.max(d.translation_m);
    }
    let rms = |s: f64| (s / heldout.max(1) as f64).sqrt();

    // The fit in the rig and board frames, against the truth (both canonical).
    let recovered = canonical_kinematics(&reframe_kinematics(&fit.kinematics, &world_from_camera, &board_from_tag.inverse()));
    let want = canonical_kinematics(&truth);
    let angle = |a: &[f64; 3], b: &[f64; 3]| Vector3::from(*a).normalize().dot(&Vector3::from(*b).normalize()).clamp(-1.0, 1.0).acos();
    Ok(KinematicsCheck {
        training_poses: m.observations.len(),
        training_missed: m.missed_readings_rad.len(),
        heldout_poses: heldout,
        heldout_rotation_rms_rad: rms(rot2),
        heldout_rotation_max_rad: rot_max,
        heldout_centre_rms_m: rms(centre2),
        heldout_centre_max_m: centre_max,
        non_orthogonality_rad: recovered.non_orthogonality_rad(),
        true_non_orthogonality_rad: truth.non_orthogonality_rad(),
        pan_direction_error_rad: angle(&recovered.pan_axis_direction_world, &want.pan_axis_direction_world),
        tilt_axis_point_error_m: (Point3::from(recovered.tilt_axis_point_board_m) - Point3::from(want.tilt_axis_point_board_m)).norm(),
        encoder_step_rad: unit.physics.encoder_step_rad(),
        fit,
        fit_secs: m.fit_secs,
        render_track_secs: m.render_track_secs,
    })
}

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if !(accuracy || timing) {
        return Ok(out);
    }
    let flir = flir_twin()?;
    let c = kinematics_check(&flir, HELDOUT_POSES, KINEMATICS_SEED)?;
    let d = kinematics_check(&dynamixel_twin(&flir)?, HELDOUT_POSES, KINEMATICS_SEED ^ 0xD1)?;
    if accuracy {
        let a = Kind::Accuracy;
        out.push(Figure::new("kinematics_rotation_deg", c.heldout_rotation_rms_rad.to_degrees(), "deg", Bound::AtMost(0.05), a));
        out.push(Figure::new("kinematics_centre_mm", c.heldout_centre_rms_m * 1e3, "mm", Bound::AtMost(0.5), a));
        out.push(Figure::new("kinematics_heldout_poses", c.heldout_poses as f64, "poses", Bound::AtLeast(50.0), a));
        out.push(Figure::new("kinematics_rotation_max_deg", c.heldout_rotation_max_rad.to_degrees(), "deg", Bound::Reported, a));
        out.push(Figure::new("kinematics_centre_max_mm", c.heldout_centre_max_m * 1e3, "mm", Bound::Reported, a));
        out.push(Figure::new("kinematics_training_poses", c.training_poses as f64, "poses", Bound::Reported, a));
        out.push(Figure::new("kinematics_training_missed_poses", c.training_missed as f64, "poses", Bound::Reported, a));
        out.push(Figure::new("kinematics_training_rotation_rms_deg", c.fit.rotation_rms_deg(), "deg", Bound::Reported, a));
        out.push(Figure::new("kinematics_training_centre_rms_mm", c.fit.translation_rms_mm(), "mm", Bound::Reported, a));
        out.push(Figure::new("kinematics_non_orthogonality_deg", c.non_orthogonality_rad.to_degrees(), "deg", Bound::Reported, a));
        out.push(Figure::new("kinematics_non_orthogonality_true_deg", c.true_non_orthogonality_rad.to_degrees(), "deg", Bound::Reported, a));
        out.push(Figure::new("kinematics_pan_direction_error_deg", c.pan_direction_error_rad.to_degrees(), "deg", Bound::Reported, a));
        out.push(Figure::new("kinematics_tilt_axis_point_error_mm", c.tilt_axis_point_error_m * 1e3, "mm", Bound::Reported, a));
        out.push(Figure::new("kinematics_dynamixel_rotation_steps", d.heldout_rotation_rms_rad / d.encoder_step_rad, "steps", Bound::AtMost(1.0), a));
        out.push(Figure::new("kinematics_dynamixel_centre_mm", d.heldout_centre_rms_m * 1e3, "mm", Bound::Reported, a));
        out.push(Figure::new("kinematics_dynamixel_training_missed_poses", d.training_missed as f64, "poses", Bound::Reported, a));
    }
    if timing {
        out.push(Figure::new("kinematics_render_track_secs", c.render_track_secs + d.render_track_secs, "s", Bound::Reported, Kind::Timing));
        out.push(Figure::new("kinematics_fit_secs", c.fit_secs, "s", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelled unit: readings on the encoder's grid within half a step of where the
    /// motor rests, the load one backlash behind, the vibration's remnant bounded.
    #[test]
    fn twin_unit_reads_on_its_step_and_lags_by_the_backlash() {
        let unit = flir_twin().unwrap();
        let step = unit.physics.encoder_step_rad();
        assert!(step > 0.0 && unit.physics.backlash_rad() > 0.0);
        for k in 0..50 {
            let target = 0.3 + 0.01 * k as f64;
            let ([reading, _], [load, _]) = unit.pose(target, 0.0, 1, k);
            assert!(((reading / step) - (reading / step).round()).abs() < 1e-9);
            assert!((reading - target).abs() <= step + 1e-12);
            let lag = reading - load;
            let slack = step / 2.0 + unit.physics.vibration_amplitude_rad() * (-1.0f64).exp() + 1e-12;
            assert!((lag - unit.physics.backlash_rad()).abs() <= slack, "{lag}");
        }
        let dxl = dynamixel_twin(&unit).unwrap();
        assert!((dxl.physics.encoder_step_deg - 360.0 / 4096.0).abs() < 1e-12);
        assert!((dxl.pan_range_rad[1].to_degrees() - 90.0).abs() < 1e-9);
    }

    /// The camera sees the board face-up at zero (the print toward it, near the image
    /// centre) and every tag corner lands in the image over the training grid.
    #[test]
    fn the_pose_camera_sees_the_board_over_the_grid() {
        let unit = flir_twin().unwrap();
        let scene = BoardScene::new(1, 1).unwrap();
        let camera_from_world = world_from_camera(&unit.physics).inverse();
        let truth = unit.physics.kinematics();
        let k = scene.intrinsics();
        for i in 0..TRAINING_PAN_STEPS {
            for j in 0..TRAINING_TILT_STEPS {
                let pan = lerp(unit.pan_range_rad, i as f64 / (TRAINING_PAN_STEPS - 1) as f64);
                let tilt = lerp(unit.tilt_range_rad, j as f64 / (TRAINING_TILT_STEPS - 1) as f64);
                let pose = camera_from_world * truth.world_from_board(pan, tilt) * board_from_tag(&scene);
                // The tag frame's z points into the print: away from the camera.
                assert!((pose.rotation * Vector3::z()).dot(&(pose * scene.centre_m()).coords.normalize()) > 0.3, "{i} {j}");
                for id in scene.board.tag_ids() {
                    for c in scene.board.tag_corners_m(id).unwrap() {
                        let p = k.project(&(pose * c)).unwrap();
                        assert!(p.x > 5.0 && p.x < 1018.0 && p.y > 5.0 && p.y < 762.0, "pan {pan} tilt {tilt}: {p:?}");
                    }
                }
            }
        }
    }
}
