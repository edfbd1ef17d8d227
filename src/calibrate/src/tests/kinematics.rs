//! `calibrate_kinematics`: synthetic poses from a known unit (axis offsets, a tilted pan
//! axis, non-orthogonality, encoder offsets), exact and with tracker-sized noise; the
//! gauge helpers; refusals of degenerate input.

use crate::{
    calibrate_kinematics, canonical_kinematics, pose_residual, reframe_kinematics, with_encoder_offsets, CalibrateError, KinematicsConfig, KinematicsObservation, PoseSigma,
    MIN_KINEMATICS_POSES,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vilcap_scene::calibration::{PanTiltKinematics, Pose, KINEMATICS_FORMAT_VERSION};
use vilcap_twin::hash::{splitmix64, unit_from_hash};

/// A unit far from ideal in every parameter: pan axis 2° off `W`'s z and 3 mm off its
/// origin, tilt axis 0.4° from square and 50 mm below the board, the board turned and
/// off the axes at zero, and both encoders off zero.
fn truth() -> PanTiltKinematics {
    let a = 0.4f64.to_radians();
    let zero = Isometry3::from_parts(Translation3::new(0.004, -0.006, 0.012), UnitQuaternion::from_euler_angles(0.01, -0.02, 0.3));
    PanTiltKinematics {
        format_version: KINEMATICS_FORMAT_VERSION,
        pan_axis_direction_world: [0.02f64.sin(), 0.0, 0.02f64.cos()],
        pan_axis_point_world_m: [0.003, -0.001, 0.2],
        tilt_axis_direction_board: [a.cos(), 0.01, a.sin()],
        tilt_axis_point_board_m: [0.02, 0.002, -0.05],
        world_from_board_at_zero: Pose::from_isometry(&zero),
        pan_encoder_offset_rad: 0.03,
        tilt_encoder_offset_rad: -0.02,
    }
}

/// The board's centre, 0.1 × 0.07 m from a corner origin (a tag board's frame).
const CENTRE_M: [f64; 3] = [0.1, 0.07, 0.0];

fn draw(seed: u64, k: u64) -> f64 {
    unit_from_hash(splitmix64(seed ^ splitmix64(k)))
}

/// A standard normal draw (Box–Muller).
fn gauss(seed: u64, k: u64) -> f64 {
    let u1 = draw(seed, 2 * k).max(1e-300);
    let u2 = draw(seed, 2 * k + 1);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Random encoder readings over ±150° pan and −45…30° tilt.
fn readings(n: usize, seed: u64) -> Vec<(f64, f64)> {
    (0..n as u64).map(|k| ((300.0 * draw(seed, 2 * k) - 150.0).to_radians(), (75.0 * draw(seed, 2 * k + 1) - 45.0).to_radians())).collect()
}

/// The truth's poses, each turned by a rotation vector and moved (at the board centre)
/// by Gaussian noise of the given σ.
fn observe(kin: &PanTiltKinematics, readings: &[(f64, f64)], sigma: Option<PoseSigma>, seed: u64) -> Vec<KinematicsObservation> {
    readings
        .iter()
        .enumerate()
        .map(|(k, (pan, tilt))| {
            let mut pose = kin.world_from_board(*pan, *tilt);
            if let Some(s) = sigma {
                let g = |c: u64| gauss(seed, 8 * k as u64 + c);
                let turn = UnitQuaternion::from_scaled_axis(Vector3::new(g(0), g(1), g(2)) * s.rotation_rad);
                let shift = Vector3::new(g(3), g(4), g(5)) * s.translation_m;
                // Turn about the centre, then shift it: the noise is the centre's.
                let centre = pose * Point3::from(CENTRE_M);
                let about_centre = Isometry3::from_parts(Translation3::from(centre.coords + shift - turn * centre.coords), turn);
                pose = about_centre * pose;
            }
            KinematicsObservation::new(*pan, *tilt, pose)
        })
        .collect()
}

fn config() -> KinematicsConfig {
    KinematicsConfig { board_point_m: CENTRE_M, ..KinematicsConfig::default() }
}

fn angle_between(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    Vector3::from(*a).normalize().dot(&Vector3::from(*b).normalize()).clamp(-1.0, 1.0).acos()
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (Vector3::from(*a) - Vector3::from(*b)).norm()
}

/// Largest pose difference between two kinematics over a set of readings.
fn worst_difference(a: &PanTiltKinematics, b: &PanTiltKinematics, readings: &[(f64, f64)]) -> (f64, f64) {
    readings.iter().fold((0.0f64, 0.0f64), |(r, t), (pan, tilt)| {
        let d = pose_residual(&a.world_from_board(*pan, *tilt), &b.world_from_board(*pan, *tilt), &Point3::from(CENTRE_M));
        (r.max(d.rotation_rad), t.max(d.translation_m))
    })
}

/// Exact poses: every parameter comes back, once the fit (encoder zero = mechanical
/// zero) is re-expressed with the truth's offsets and both are in canonical form.
#[test]
fn exact_poses_recover_every_parameter() {
    let truth = truth();
    let fit = calibrate_kinematics(&observe(&truth, &readings(30, 1), None, 0), &config()).unwrap();
    assert_eq!(fit.kinematics.pan_encoder_offset_rad, 0.0);
    assert!(fit.rotation_rms_rad < 1e-10 && fit.translation_rms_m < 1e-10, "{fit:?}");
    let est = canonical_kinematics(&with_encoder_offsets(&fit.kinematics, truth.pan_encoder_offset_rad, truth.tilt_encoder_offset_rad));
    let want = canonical_kinematics(&truth);
    assert!(angle_between(&est.pan_axis_direction_world, &want.pan_axis_direction_world) < 1e-9, "{est:?}\n{want:?}");
    assert!(angle_between(&est.tilt_axis_direction_board, &want.tilt_axis_direction_board) < 1e-9);
    assert!(distance(&est.pan_axis_point_world_m, &want.pan_axis_point_world_m) < 1e-9);
    assert!(distance(&est.tilt_axis_point_board_m, &want.tilt_axis_point_board_m) < 1e-9);
    let zero = pose_residual(&est.world_from_board_at_zero.to_isometry(), &want.world_from_board_at_zero.to_isometry(), &Point3::origin());
    assert!(zero.rotation_rad < 1e-9 && zero.translation_m < 1e-9, "{zero:?}");
    assert!((fit.kinematics.non_orthogonality_rad() - truth.non_orthogonality_rad()).abs() < 1e-9);
    // The truth's 0.4° from square is a real signal the fit sees, not a default.
    assert!(truth.non_orthogonality_rad().abs() > 0.006);
    // Its canonical points are the feet of the perpendiculars from the origins.
    assert!(Vector3::from(est.pan_axis_point_world_m).dot(&Vector3::from(est.pan_axis_direction_world)).abs() < 1e-12);
}

/// An encoder counting the other way (pan axis along −z) is found as such: the search
/// covers both signs.
#[test]
fn reversed_axes_are_found() {
    let mut truth = truth();
    truth.pan_axis_direction_world = [0.0, 0.01, -1.0];
    truth.tilt_axis_direction_board = [-1.0, 0.0, 0.003];
    let reads = readings(20, 2);
    let fit = calibrate_kinematics(&observe(&truth, &reads, None, 0), &config()).unwrap();
    let (r, t) = worst_difference(&fit.kinematics, &truth, &readings(50, 99));
    assert!(r < 1e-9 && t < 1e-9, "{r} rad, {t} m");
}

/// Tracker-sized noise (0.02°, 0.2 mm): held-out poses predicted far better than one
/// tracked pose, the residual the size of the noise, and the stated σ honest.
#[test]
fn noisy_poses_predict_held_out_poses() {
    let truth = truth();
    let sigma = PoseSigma { rotation_rad: 0.02f64.to_radians(), translation_m: 2e-4 };
    let fit = calibrate_kinematics(&observe(&truth, &readings(60, 3), Some(sigma), 17), &KinematicsConfig { sigma, ..config() }).unwrap();
    // Six residuals a pose against 14 parameters: the RMS of three noisy components.
    let expected_rot = sigma.rotation_rad * 3f64.sqrt();
    assert!(fit.rotation_rms_rad > 0.7 * expected_rot && fit.rotation_rms_rad < 1.2 * expected_rot, "{} vs {expected_rot}", fit.rotation_rms_rad);
    let heldout = readings(100, 4);
    let (mut rot2, mut t2) = (0.0, 0.0);
    for (pan, tilt) in &heldout {
        let d = pose_residual(&fit.kinematics.world_from_board(*pan, *tilt), &truth.world_from_board(*pan, *tilt), &Point3::from(CENTRE_M));
        rot2 += d.rotation_rad.powi(2);
        t2 += d.translation_m.powi(2);
    }
    let (rot_rms, t_rms) = ((rot2 / 100.0).sqrt(), (t2 / 100.0).sqrt());
    assert!(rot_rms < 0.5 * expected_rot, "{} deg", rot_rms.to_degrees());
    assert!(t_rms < 0.5 * 2e-4 * 3f64.sqrt(), "{} mm", t_rms * 1e3);
    let non_orth_error = (fit.kinematics.non_orthogonality_rad() - truth.non_orthogonality_rad()).abs();
    // Noise of 0.02° a pose leaves it to ≈ 0.01°; the truth's 0.4° is far beyond.
    assert!(non_orth_error < 0.03f64.to_radians(), "{}°", non_orth_error.to_degrees());
    // The stated direction σ is about the size of the actual direction error.
    let pan_error = angle_between(&fit.kinematics.pan_axis_direction_world, &truth.pan_axis_direction_world);
    assert!(fit.pan_axis_direction_sigma_rad > 0.0 && fit.pan_axis_direction_sigma_rad < 1e-4);
    assert!(pan_error < 5.0 * fit.pan_axis_direction_sigma_rad, "{pan_error} vs σ {}", fit.pan_axis_direction_sigma_rad);
    assert!(fit.tilt_axis_point_sigma_m > 0.0 && fit.tilt_axis_point_sigma_m < 1e-3, "{}", fit.tilt_axis_point_sigma_m);
}

/// Fitted in a camera's frame and moved into the rig frame with its extrinsics, the
/// result predicts the rig-frame poses; moved into another board frame, that frame's.
#[test]
fn fit_in_camera_frame_reframes_into_rig_frame() {
    let truth = truth();
    let world_from_camera = Isometry3::from_parts(Translation3::new(0.1, -0.4, 0.6), UnitQuaternion::from_euler_angles(2.5, 0.2, -0.4));
    let reads = readings(25, 5);
    let obs: Vec<_> = observe(&truth, &reads, None, 0)
        .into_iter()
        .map(|o| KinematicsObservation::from_camera(o.pan_rad, o.tilt_rad, &Isometry3::identity(), &(world_from_camera.inverse() * o.world_from_board)))
        .collect();
    let fit = calibrate_kinematics(&obs, &config()).unwrap();
    let in_world = reframe_kinematics(&fit.kinematics, &world_from_camera, &Isometry3::identity());
    let (r, t) = worst_difference(&in_world, &truth, &readings(40, 6));
    assert!(r < 1e-9 && t < 1e-9, "{r} rad, {t} m");
    // Board frame moved: the board's poses compose with it.
    let board_from_new = Isometry3::from_parts(Translation3::new(-0.1, 0.07, 0.0), UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0));
    let moved = reframe_kinematics(&truth, &Isometry3::identity(), &board_from_new);
    let p = truth.world_from_board(0.4, -0.3) * board_from_new;
    let d = pose_residual(&moved.world_from_board(0.4, -0.3), &p, &Point3::origin());
    assert!(d.rotation_rad < 1e-12 && d.translation_m < 1e-12);
    // The non-orthogonality belongs to the unit, not the frames.
    assert!((moved.non_orthogonality_rad() - truth.non_orthogonality_rad()).abs() < 1e-12);
}

/// Re-expressing the encoder zero changes no pose (the gauge the fit fixes).
#[test]
fn encoder_offsets_are_a_gauge() {
    let truth = truth();
    let other = with_encoder_offsets(&truth, -0.4, 0.25);
    assert_eq!((other.pan_encoder_offset_rad, other.tilt_encoder_offset_rad), (-0.4, 0.25));
    assert_ne!(other.world_from_board_at_zero, truth.world_from_board_at_zero);
    let (r, t) = worst_difference(&other, &truth, &readings(30, 7));
    assert!(r < 1e-12 && t < 1e-12, "{r} rad, {t} m");
}

/// Per-pose σ weigh the poses: a pose with a gross error and a huge σ leaves the fit
/// exact on the rest; with the default σ it spoils it.
#[test]
fn per_pose_sigma_weighs_the_poses() {
    let truth = truth();
    let mut obs = observe(&truth, &readings(20, 8), None, 0);
    obs[3].world_from_board = Isometry3::translation(0.01, 0.0, 0.0) * obs[3].world_from_board;
    let spoilt = calibrate_kinematics(&obs, &config()).unwrap();
    assert!(spoilt.translation_rms_m > 1e-4, "{}", spoilt.translation_rms_m);
    obs[3].sigma = Some(PoseSigma { rotation_rad: 1.0, translation_m: 1e3 });
    let fit = calibrate_kinematics(&obs, &config()).unwrap();
    let (r, t) = worst_difference(&fit.kinematics, &truth, &readings(30, 9));
    assert!(r < 1e-8 && t < 1e-8, "{r} rad, {t} m");
    // The outlier's own residual shows it.
    assert!(fit.residuals[3].translation_m > 9e-3 && fit.residuals[2].translation_m < 1e-8);
}

#[test]
fn too_few_poses_are_refused() {
    let obs = observe(&truth(), &readings(MIN_KINEMATICS_POSES - 1, 10), None, 0);
    assert_eq!(calibrate_kinematics(&obs, &config()), Err(CalibrateError::TooFewPoses { found: MIN_KINEMATICS_POSES - 1, need: MIN_KINEMATICS_POSES }));
}

/// Only one axis moved: the other has no line, and the refusal names it.
#[test]
fn one_axis_only_is_degenerate() {
    let truth = truth();
    let pan_only: Vec<(f64, f64)> = (0..12).map(|k| ((k as f64 * 20.0 - 110.0).to_radians(), 0.1)).collect();
    match calibrate_kinematics(&observe(&truth, &pan_only, None, 0), &config()) {
        Err(CalibrateError::DegenerateMotion { reason }) => assert!(reason.contains("tilt"), "{reason}"),
        other => panic!("{other:?}"),
    }
    // Tilt over 2°, under the 5° the config asks.
    let small_tilt: Vec<(f64, f64)> = (0..12).map(|k| ((k as f64 * 20.0 - 110.0).to_radians(), (k % 3) as f64 * 1f64.to_radians())).collect();
    match calibrate_kinematics(&observe(&truth, &small_tilt, None, 0), &config()) {
        Err(CalibrateError::DegenerateMotion { reason }) => assert!(reason.contains("tilt readings span 2.000°"), "{reason}"),
        other => panic!("{other:?}"),
    }
    let tilt_only: Vec<(f64, f64)> = (0..12).map(|k| (0.2, (k as f64 * 6.0 - 40.0).to_radians())).collect();
    match calibrate_kinematics(&observe(&truth, &tilt_only, None, 0), &config()) {
        Err(CalibrateError::DegenerateMotion { reason }) => assert!(reason.contains("pan"), "{reason}"),
        other => panic!("{other:?}"),
    }
}

/// No grid needed: tilt moved only at pan 0 and pan only at tilt 0 (an L-shaped sweep)
/// determines the model, and the fit is exact.
#[test]
fn an_l_shaped_sweep_is_enough() {
    let truth = truth();
    let mut reads: Vec<(f64, f64)> = (0..6).map(|k| ((k as f64 * 40.0 - 100.0).to_radians(), 0.0)).collect();
    reads.extend((1..6).map(|k| (0.0, (k as f64 * 12.0 - 40.0).to_radians())));
    let fit = calibrate_kinematics(&observe(&truth, &reads, None, 0), &config()).unwrap();
    let (r, t) = worst_difference(&fit.kinematics, &truth, &readings(30, 11));
    assert!(r < 1e-8 && t < 1e-8, "{r} rad, {t} m");
}

#[test]
fn iteration_limit_and_bad_input_are_refused() {
    let truth = truth();
    let sigma = PoseSigma { rotation_rad: 0.02f64.to_radians(), translation_m: 2e-4 };
    let obs = observe(&truth, &readings(20, 12), Some(sigma), 3);
    match calibrate_kinematics(&obs, &KinematicsConfig { max_iterations: 1, ..config() }) {
        Err(CalibrateError::NotConverged { iterations: 1, .. }) => {}
        other => panic!("{other:?}"),
    }
    let mut bad = obs.clone();
    bad[4].tilt_rad = f64::NAN;
    match calibrate_kinematics(&bad, &config()) {
        Err(CalibrateError::InvalidInput { input, .. }) => assert_eq!(input, "pose 4"),
        other => panic!("{other:?}"),
    }
    let mut bad = obs.clone();
    bad[2].sigma = Some(PoseSigma { rotation_rad: 0.0, translation_m: 1e-3 });
    assert!(matches!(calibrate_kinematics(&bad, &config()), Err(CalibrateError::InvalidInput { .. })));
    assert!(matches!(calibrate_kinematics(&obs, &KinematicsConfig { board_point_m: [f64::INFINITY, 0.0, 0.0], ..config() }), Err(CalibrateError::InvalidInput { .. })));
}

/// Many poses, far apart on both axes, but only two distinct ones: their relative motion
/// is one screw, which cannot give two axes. The spans pass; the Jacobian check refuses.
#[test]
fn two_distinct_poses_are_degenerate() {
    let reads: Vec<(f64, f64)> = (0..12).map(|k| if k % 2 == 0 { (-1.0, -0.5) } else { (1.2, 0.4) }).collect();
    match calibrate_kinematics(&observe(&truth(), &reads, None, 0), &config()) {
        Err(CalibrateError::DegenerateMotion { reason }) => assert!(reason.contains("undetermined"), "{reason}"),
        other => panic!("{other:?}"),
    }
}

/// Both axes always moved together (pan = tilt) is not degenerate: the poses' curve is
/// no one-parameter subgroup, so it still carries both axes (exactly, without noise).
#[test]
fn axes_moved_in_lockstep_still_determine_the_unit() {
    let truth = truth();
    let reads: Vec<(f64, f64)> = (0..15).map(|k| ((k as f64 * 5.0 - 35.0).to_radians(), (k as f64 * 5.0 - 35.0).to_radians())).collect();
    let fit = calibrate_kinematics(&observe(&truth, &reads, None, 0), &config()).unwrap();
    let (r, t) = worst_difference(&fit.kinematics, &truth, &readings(30, 13));
    assert!(r < 1e-8 && t < 1e-8, "{r} rad, {t} m");
}
