//! Pan/tilt kinematics from tracked board poses: the axes' lines (direction and a point
//! each), the board's pose at mechanical zero, and the encoder offsets of
//! `vilcap_scene::calibration::PanTiltKinematics`, from poses where both the encoders'
//! readings and the board's pose (fiducial tracking) are known.
//!
//! # Model and residuals
//! The scene crate's convention, nothing else:
//! `world_from_board(pan, tilt) = Rot_W(pan axis, pan) · world_from_board_at_zero ·
//! Rot_B(tilt axis, tilt)`, each `Rot` a turn about a line. `W` is whatever fixed frame
//! the observations are given in — the rig's, or the tracking camera's own (then
//! [`reframe_kinematics`] with the camera's extrinsics moves the result into the rig
//! frame). The camera's pose is therefore not a parameter: a rigid change of `W` is
//! taken up exactly by the pan axis and the board-at-zero pose, so it is a gauge freedom,
//! not something the poses could determine.
//!
//! Each pose gives six residuals: the rotation error (the rotation vector of
//! `R_model⁻¹ R_tracked`, in the board frame) over its σ, and the position error of one
//! board point ([`KinematicsConfig::board_point_m`], best the board's centre, where a
//! tracker's translation is least coupled to its rotation error) over its σ. Levenberg–
//! Marquardt minimises their sum of squares over 14 parameters: each axis direction (2,
//! on its tangent plane), each axis point (2, across its axis), the board-at-zero pose
//! (6). The Jacobian is by central differences: the model is cheap and a few tens of
//! poses give a 14-column problem.
//!
//! # Gauge (what the poses cannot tell, fixed explicitly)
//! - A point of an axis may slide along it: the fit reports the point **closest to the
//!   origin** of its frame (`W` for pan, `B` for tilt); [`canonical_kinematics`] brings
//!   any kinematics to that form so two compare field by field.
//! - The encoder offsets trade with the board-at-zero pose: `Rot_W(pan, θ − o − δ) ·
//!   (Rot_W(pan, δ) · M₀)` is the same unit for every `δ`, and likewise for tilt. The fit
//!   defines mechanical zero as **encoder zero** (both offsets 0): `world_from_board_at_zero`
//!   is the board at encoder reading (0, 0). [`with_encoder_offsets`] re-expresses the
//!   result for any other choice of zero (a nominal mount, another calibration's).
//! - A backlash taken up the same way at every pose (the plan's approach direction) is
//!   a constant lag of the load behind the encoder, so it is absorbed into that same
//!   zero: the kinematics predict where the board is for poses approached that way.
//!
//! # Initial guess
//! Rotation only, then translation by linear least squares. For a candidate pan
//! direction `d`, `Rot(d, −pan_i) R_i = R₀ Rot(t, tilt_i)` for every pose: the tilt
//! direction `t` follows from the relative rotations between poses of different tilt,
//! `R₀` from the rotation average, and the remaining rotation error scores `d`. The best
//! `d` over a Fibonacci sphere of candidates (both signs, so the encoder's direction of
//! turn needs no assumption), refined by a shrinking pattern search, fixes the
//! rotations; with them the board point's position is linear in the two axis points and
//! `M₀`'s translation. Nothing is asked of the poses' layout (no grid, no equal-tilt
//! pairs).
//!
//! # Refusals
//! Fewer than [`MIN_KINEMATICS_POSES`] poses; an axis whose readings span less than
//! `min_axis_span_rad` (it did not move enough to have a line); motion that leaves some
//! parameter undetermined (the Jacobian's column-scaled normal matrix singular at the
//! solution, such as poses that repeat only two distinct settings: one screw motion
//! between them cannot give two axes); an iteration limit reached.

use crate::error::CalibrateError;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, SMatrix, SVector, Translation3, Unit, UnitQuaternion, Vector3};
use vilcap_scene::calibration::{PanTiltKinematics, Pose, KINEMATICS_FORMAT_VERSION};

/// Fewest poses the fit takes: 14 parameters from 6 residuals each would need 3, but the
/// initial guess needs relative rotations about each axis and the residual a few
/// degrees of freedom to be a measure of fit.
pub const MIN_KINEMATICS_POSES: usize = 6;

const PARAMS: usize = 14;
/// Pan-direction candidates of the initial rotation search (≈ 5° apart on the sphere).
const DIRECTION_CANDIDATES: usize = 1500;
/// Central-difference step of the Jacobian (radians and metres alike: the rig's lengths
/// are tenths of a metre, so 1e-6 keeps the truncation error near 1e-12).
const JACOBIAN_STEP: f64 = 1e-6;
/// Smallest eigenvalue of the column-scaled normal matrix (1 on its diagonal) below
/// which some combination of parameters is taken as undetermined.
const DEGENERATE_EIGENVALUE: f64 = 1e-9;

/// How well a tracked pose is known: the σ of its rotation (any axis) and of the board
/// point's position (any direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSigma {
    pub rotation_rad: f64,
    pub translation_m: f64,
}

/// One pose: the encoders' readings and where the board was seen.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicsObservation {
    pub pan_rad: f64,
    pub tilt_rad: f64,
    /// The tracked board in the fit's frame `W` (`p_W = world_from_board · p_B`).
    pub world_from_board: Isometry3<f64>,
    /// This pose's own uncertainty; `None`: the config's.
    pub sigma: Option<PoseSigma>,
}

impl KinematicsObservation {
    pub fn new(pan_rad: f64, tilt_rad: f64, world_from_board: Isometry3<f64>) -> KinematicsObservation {
        KinematicsObservation { pan_rad, tilt_rad, world_from_board, sigma: None }
    }

    /// A pose tracked by a camera at `world_from_camera` (its extrinsics; the identity to
    /// fit in the camera's own frame).
    pub fn from_camera(pan_rad: f64, tilt_rad: f64, world_from_camera: &Isometry3<f64>, camera_from_board: &Isometry3<f64>) -> KinematicsObservation {
        KinematicsObservation::new(pan_rad, tilt_rad, world_from_camera * camera_from_board)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct KinematicsConfig {
    /// The σ of a pose without its own (default: 0.02°, 0.2 mm, a board tracker's size).
    pub sigma: PoseSigma,
    /// The board point whose position the translation residual compares, in `B`.
    pub board_point_m: [f64; 3],
    /// Each axis's readings must span at least this (default 5°): over less, a rotation
    /// of a few tracker-σ cannot place its line.
    pub min_axis_span_rad: f64,
    pub max_iterations: usize,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        KinematicsConfig {
            sigma: PoseSigma { rotation_rad: 0.02f64.to_radians(), translation_m: 2e-4 },
            board_point_m: [0.0; 3],
            min_axis_span_rad: 5f64.to_radians(),
            max_iterations: 100,
        }
    }
}

/// How far a pose is from another: the angle of the rotation between them, and the
/// distance between where each puts one board point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseResidual {
    pub rotation_rad: f64,
    pub translation_m: f64,
}

/// `estimated` against `reference` (both `frame_from_board`), at `board_point_m`.
pub fn pose_residual(estimated: &Isometry3<f64>, reference: &Isometry3<f64>, board_point_m: &Point3<f64>) -> PoseResidual {
    PoseResidual {
        rotation_rad: (estimated.rotation.inverse() * reference.rotation).angle(),
        translation_m: (estimated * board_point_m - reference * board_point_m).norm(),
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct KinematicsFit {
    /// In the fit's gauge: encoder offsets 0, axis points closest to their frames' origins.
    pub kinematics: PanTiltKinematics,
    /// RMS over the poses of the fit's own residuals (model against tracked pose).
    pub rotation_rms_rad: f64,
    pub translation_rms_m: f64,
    /// Per pose, in the observations' order.
    pub residuals: Vec<PoseResidual>,
    pub iterations: usize,
    /// Standard deviations from the Jacobian at the solution, scaled by the residual
    /// (the larger of each pair of tangent components): how well the poses fix the axes.
    pub pan_axis_direction_sigma_rad: f64,
    pub tilt_axis_direction_sigma_rad: f64,
    pub pan_axis_point_sigma_m: f64,
    pub tilt_axis_point_sigma_m: f64,
}

impl KinematicsFit {
    pub fn rotation_rms_deg(&self) -> f64 {
        self.rotation_rms_rad.to_degrees()
    }
    pub fn translation_rms_mm(&self) -> f64 {
        self.translation_rms_m * 1e3
    }
}

/// A turn by `angle_rad` about the line through `point` along unit `direction`
/// (the scene crate's `Rot(line, θ)`).
fn turn_about(direction: &Vector3<f64>, point: &Vector3<f64>, angle_rad: f64) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_axis_angle(&Unit::new_normalize(*direction), angle_rad);
    Isometry3::from_parts(Translation3::from(point - rotation * point), rotation)
}

/// Two unit vectors spanning the plane normal to `d` (deterministic in `d`).
fn tangent_basis(d: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if d.x.abs() < 0.6 { Vector3::x() } else { Vector3::y() };
    let e1 = d.cross(&helper).normalize();
    (e1, d.cross(&e1))
}

/// The model in the fit's parameters: unit directions, points across their axes.
#[derive(Debug, Clone, PartialEq)]
struct Model {
    pan_direction: Vector3<f64>,
    pan_point: Vector3<f64>,
    tilt_direction: Vector3<f64>,
    tilt_point: Vector3<f64>,
    zero: Isometry3<f64>,
}

impl Model {
    fn world_from_board(&self, pan_rad: f64, tilt_rad: f64) -> Isometry3<f64> {
        turn_about(&self.pan_direction, &self.pan_point, pan_rad) * self.zero * turn_about(&self.tilt_direction, &self.tilt_point, tilt_rad)
    }

    /// The model moved by `delta` on its manifold (tangent steps for the directions,
    /// steps across the axis for the points, a left rotation vector and a translation for
    /// the board at zero).
    fn perturbed(&self, delta: &SVector<f64, PARAMS>) -> Model {
        let (p1, p2) = tangent_basis(&self.pan_direction);
        let (t1, t2) = tangent_basis(&self.tilt_direction);
        let rotation = UnitQuaternion::from_scaled_axis(Vector3::new(delta[8], delta[9], delta[10])) * self.zero.rotation;
        let translation = self.zero.translation.vector + Vector3::new(delta[11], delta[12], delta[13]);
        Model {
            pan_direction: (self.pan_direction + p1 * delta[0] + p2 * delta[1]).normalize(),
            pan_point: self.pan_point + p1 * delta[2] + p2 * delta[3],
            tilt_direction: (self.tilt_direction + t1 * delta[4] + t2 * delta[5]).normalize(),
            tilt_point: self.tilt_point + t1 * delta[6] + t2 * delta[7],
            zero: Isometry3::from_parts(Translation3::from(translation), rotation),
        }
    }

    /// Each point moved along its axis to the closest to its frame's origin (the gauge):
    /// the same unit.
    fn canonical(mut self) -> Model {
        self.pan_point -= self.pan_direction * self.pan_direction.dot(&self.pan_point);
        self.tilt_point -= self.tilt_direction * self.tilt_direction.dot(&self.tilt_point);
        self
    }

    fn kinematics(&self) -> PanTiltKinematics {
        PanTiltKinematics {
            format_version: KINEMATICS_FORMAT_VERSION,
            pan_axis_direction_world: self.pan_direction.into(),
            pan_axis_point_world_m: self.pan_point.into(),
            tilt_axis_direction_board: self.tilt_direction.into(),
            tilt_axis_point_board_m: self.tilt_point.into(),
            world_from_board_at_zero: Pose::from_isometry(&self.zero),
            pan_encoder_offset_rad: 0.0,
            tilt_encoder_offset_rad: 0.0,
        }
    }
}

/// The same unit (every pose equal) with its encoder offsets set to the given ones: the
/// board-at-zero pose takes up the difference (`M₀' = Rot_W(pan, Δ_pan) · M₀ ·
/// Rot_B(tilt, Δ_tilt)`).
pub fn with_encoder_offsets(kinematics: &PanTiltKinematics, pan_encoder_offset_rad: f64, tilt_encoder_offset_rad: f64) -> PanTiltKinematics {
    let pan = turn_about(&Vector3::from(kinematics.pan_axis_direction_world), &Vector3::from(kinematics.pan_axis_point_world_m), pan_encoder_offset_rad - kinematics.pan_encoder_offset_rad);
    let tilt = turn_about(&Vector3::from(kinematics.tilt_axis_direction_board), &Vector3::from(kinematics.tilt_axis_point_board_m), tilt_encoder_offset_rad - kinematics.tilt_encoder_offset_rad);
    PanTiltKinematics {
        world_from_board_at_zero: Pose::from_isometry(&(pan * kinematics.world_from_board_at_zero.to_isometry() * tilt)),
        pan_encoder_offset_rad,
        tilt_encoder_offset_rad,
        ..kinematics.clone()
    }
}

/// The same unit in other frames: `W' = new_world_from_world · W` (a camera's fit into
/// the rig frame with the camera's extrinsics) and a board frame `B'` given by
/// `board_from_new_board` (the tracked board's frame into the object's).
pub fn reframe_kinematics(kinematics: &PanTiltKinematics, new_world_from_world: &Isometry3<f64>, board_from_new_board: &Isometry3<f64>) -> PanTiltKinematics {
    let new_board_from_board = board_from_new_board.inverse();
    let zero = new_world_from_world * kinematics.world_from_board_at_zero.to_isometry() * board_from_new_board;
    PanTiltKinematics {
        pan_axis_direction_world: (new_world_from_world.rotation * Vector3::from(kinematics.pan_axis_direction_world)).into(),
        pan_axis_point_world_m: (new_world_from_world * Point3::from(kinematics.pan_axis_point_world_m)).coords.into(),
        tilt_axis_direction_board: (new_board_from_board.rotation * Vector3::from(kinematics.tilt_axis_direction_board)).into(),
        tilt_axis_point_board_m: (new_board_from_board * Point3::from(kinematics.tilt_axis_point_board_m)).coords.into(),
        world_from_board_at_zero: Pose::from_isometry(&zero),
        ..kinematics.clone()
    }
}

/// The same unit in the fit's form — unit directions, each axis point the one closest
/// to its frame's origin — so two kinematics of the same gauge compare field by field.
pub fn canonical_kinematics(kinematics: &PanTiltKinematics) -> PanTiltKinematics {
    let model = Model {
        pan_direction: Vector3::from(kinematics.pan_axis_direction_world).normalize(),
        pan_point: Vector3::from(kinematics.pan_axis_point_world_m),
        tilt_direction: Vector3::from(kinematics.tilt_axis_direction_board).normalize(),
        tilt_point: Vector3::from(kinematics.tilt_axis_point_board_m),
        zero: kinematics.world_from_board_at_zero.to_isometry(),
    }
    .canonical();
    PanTiltKinematics { pan_encoder_offset_rad: kinematics.pan_encoder_offset_rad, tilt_encoder_offset_rad: kinematics.tilt_encoder_offset_rad, ..model.kinematics() }
}

fn check_input(observations: &[KinematicsObservation], config: &KinematicsConfig) -> Result<(), CalibrateError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(config.sigma.rotation_rad) && positive(config.sigma.translation_m)) {
        return Err(CalibrateError::invalid("config.sigma", "both σ must be finite and above zero"));
    }
    if !config.board_point_m.iter().all(|v| v.is_finite()) {
        return Err(CalibrateError::invalid("config.board_point_m", "must be finite"));
    }
    if !(config.min_axis_span_rad.is_finite() && config.min_axis_span_rad >= 0.0) {
        return Err(CalibrateError::invalid("config.min_axis_span_rad", "must be finite and zero or more"));
    }
    if config.max_iterations == 0 {
        return Err(CalibrateError::invalid("config.max_iterations", "must be at least 1"));
    }
    for (k, o) in observations.iter().enumerate() {
        let pose = &o.world_from_board;
        let q = pose.rotation.quaternion();
        if !(o.pan_rad.is_finite() && o.tilt_rad.is_finite()) {
            return Err(CalibrateError::invalid(format!("pose {k}"), "encoder readings must be finite"));
        }
        if !(pose.translation.vector.iter().all(|v| v.is_finite()) && q.coords.iter().all(|v| v.is_finite())) {
            return Err(CalibrateError::invalid(format!("pose {k}"), "the board pose must be finite"));
        }
        if let Some(s) = o.sigma {
            if !(positive(s.rotation_rad) && positive(s.translation_m)) {
                return Err(CalibrateError::invalid(format!("pose {k}"), "its σ must be finite and above zero"));
            }
        }
    }
    if observations.len() < MIN_KINEMATICS_POSES {
        return Err(CalibrateError::TooFewPoses { found: observations.len(), need: MIN_KINEMATICS_POSES });
    }
    let pans: Vec<f64> = observations.iter().map(|o| o.pan_rad).collect();
    let tilts: Vec<f64> = observations.iter().map(|o| o.tilt_rad).collect();
    for (axis, readings) in [("pan", pans), ("tilt", tilts)] {
        let (lo, hi) = readings.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
        if hi - lo < config.min_axis_span_rad {
            return Err(CalibrateError::DegenerateMotion {
                reason: format!(
                    "the {axis} readings span {:.3}°, at least {:.3}° needed (an axis that does not move has no line to find)",
                    (hi - lo).to_degrees(),
                    config.min_axis_span_rad.to_degrees()
                ),
            });
        }
    }
    Ok(())
}

/// Residuals of every pose, each over its σ (rotation vector, then board-point offset).
fn residuals(model: &Model, observations: &[KinematicsObservation], config: &KinematicsConfig) -> DVector<f64> {
    let point = Point3::from(config.board_point_m);
    let mut r = DVector::zeros(6 * observations.len());
    for (k, o) in observations.iter().enumerate() {
        let sigma = o.sigma.unwrap_or(config.sigma);
        let predicted = model.world_from_board(o.pan_rad, o.tilt_rad);
        let rotation = (predicted.rotation.inverse() * o.world_from_board.rotation).scaled_axis() / sigma.rotation_rad;
        let offset = (o.world_from_board * point - predicted * point) / sigma.translation_m;
        r.fixed_rows_mut::<3>(6 * k).copy_from(&rotation);
        r.fixed_rows_mut::<3>(6 * k + 3).copy_from(&offset);
    }
    r
}

fn jacobian(model: &Model, observations: &[KinematicsObservation], config: &KinematicsConfig) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(6 * observations.len(), PARAMS);
    for c in 0..PARAMS {
        let mut step = SVector::<f64, PARAMS>::zeros();
        step[c] = JACOBIAN_STEP;
        let plus = residuals(&model.perturbed(&step), observations, config);
        let minus = residuals(&model.perturbed(&(-step)), observations, config);
        j.set_column(c, &((plus - minus) / (2.0 * JACOBIAN_STEP)));
    }
    j
}

/// Points spread evenly over the unit sphere.
fn fibonacci_sphere(n: usize) -> impl Iterator<Item = Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n).map(move |i| {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * i as f64;
        Vector3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

/// Rotation-only fit for a given pan direction: the tilt direction (in `B`), `R₀` and
/// the sum of squared rotation errors (radians²); `None` where the tilt is not seen.
fn rotations_for_pan(pan_direction: &Vector3<f64>, observations: &[KinematicsObservation]) -> Option<(Vector3<f64>, UnitQuaternion<f64>, f64)> {
    let axis = Unit::new_normalize(*pan_direction);
    // R'_k = Rot(d, −pan_k) R_k, which the model says is R₀ Rot(t, tilt_k).
    let unpanned: Vec<UnitQuaternion<f64>> = observations.iter().map(|o| UnitQuaternion::from_axis_angle(&axis, -o.pan_rad) * o.world_from_board.rotation).collect();
    let by_tilt = |a: &usize, b: &usize| observations[*a].tilt_rad.total_cmp(&observations[*b].tilt_rad);
    let lo = (0..observations.len()).min_by(by_tilt)?;
    let hi = (0..observations.len()).max_by(by_tilt)?;
    // Each pose against the pose of most different tilt: R'_j⁻¹ R'_k = Rot(t, tilt_k − tilt_j).
    let mut sum = Vector3::zeros();
    for (k, o) in observations.iter().enumerate() {
        let j = if (o.tilt_rad - observations[lo].tilt_rad).abs() >= (o.tilt_rad - observations[hi].tilt_rad).abs() { lo } else { hi };
        let dt = o.tilt_rad - observations[j].tilt_rad;
        if dt.abs() > 1e-9 {
            sum += (unpanned[j].inverse() * unpanned[k]).scaled_axis() * dt.signum();
        }
    }
    let tilt_direction = sum.try_normalize(1e-12)?;
    let tilt_axis = Unit::new_unchecked(tilt_direction);
    let zeros: Vec<UnitQuaternion<f64>> = unpanned.iter().zip(observations).map(|(q, o)| q * UnitQuaternion::from_axis_angle(&tilt_axis, -o.tilt_rad)).collect();
    // Rotation average: sign-aligned quaternion sum, normalised (exact for equal inputs).
    let reference = zeros[0].quaternion().coords;
    let mean = zeros.iter().fold(nalgebra::Vector4::zeros(), |acc, q| {
        let c = q.quaternion().coords;
        if c.dot(&reference) < 0.0 {
            acc - c
        } else {
            acc + c
        }
    });
    let zero = UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(mean.try_normalize(1e-12)?));
    let cost = zeros.iter().map(|q| (zero.inverse() * q).angle().powi(2)).sum();
    Some((tilt_direction, zero, cost))
}

/// The initial rotations: the best pan direction over the sphere, then a pattern search.
fn initial_rotations(observations: &[KinematicsObservation]) -> Option<(Vector3<f64>, Vector3<f64>, UnitQuaternion<f64>)> {
    let score = |d: &Vector3<f64>| rotations_for_pan(d, observations).map(|(t, r, c)| (*d, t, r, c));
    let mut best = fibonacci_sphere(DIRECTION_CANDIDATES).filter_map(|d| score(&d)).min_by(|a, b| a.3.total_cmp(&b.3))?;
    let mut step_rad = 0.1;
    while step_rad > 1e-7 {
        let (e1, e2) = tangent_basis(&best.0);
        let improved = [e1, -e1, e2, -e2, e1 + e2, e1 - e2, -e1 + e2, -e1 - e2]
            .iter()
            .filter_map(|e| score(&(best.0 + e * step_rad).normalize()))
            .min_by(|a, b| a.3.total_cmp(&b.3))
            .filter(|c| c.3 < best.3);
        match improved {
            Some(c) => best = c,
            None => step_rad /= 2.0,
        }
    }
    Some((best.0, best.1, best.2))
}

/// With the rotations fixed, the board point's position is linear in the pan axis point
/// `q_p`, the tilt axis point `q_t` and `M₀`'s translation `t₀`:
/// `y = R_a R₀ R_b p + R_a R₀ (I − R_b) q_t + R_a t₀ + (I − R_a) q_p`, with the gauge rows
/// `d_p · q_p = 0` and `d_t · q_t = 0`.
fn initial_translations(pan_direction: &Vector3<f64>, tilt_direction: &Vector3<f64>, zero: &UnitQuaternion<f64>, observations: &[KinematicsObservation], config: &KinematicsConfig) -> Option<Model> {
    let p = Vector3::from(config.board_point_m);
    let n = observations.len();
    let mut a = DMatrix::zeros(3 * n + 2, 9);
    let mut b = DVector::zeros(3 * n + 2);
    let (pan_axis, tilt_axis) = (Unit::new_normalize(*pan_direction), Unit::new_normalize(*tilt_direction));
    let identity = nalgebra::Matrix3::identity();
    for (k, o) in observations.iter().enumerate() {
        let ra = UnitQuaternion::from_axis_angle(&pan_axis, o.pan_rad).to_rotation_matrix().into_inner();
        let rb = UnitQuaternion::from_axis_angle(&tilt_axis, o.tilt_rad).to_rotation_matrix().into_inner();
        let r0 = zero.to_rotation_matrix().into_inner();
        let w = 1.0 / o.sigma.unwrap_or(config.sigma).translation_m;
        a.view_mut((3 * k, 0), (3, 3)).copy_from(&((identity - ra) * w));
        a.view_mut((3 * k, 3), (3, 3)).copy_from(&(ra * r0 * (identity - rb) * w));
        a.view_mut((3 * k, 6), (3, 3)).copy_from(&(ra * w));
        let y = o.world_from_board * Point3::from(p);
        b.rows_mut(3 * k, 3).copy_from(&((y.coords - ra * r0 * rb * p) * w));
    }
    let gauge_weight = 1.0 / config.sigma.translation_m;
    a.view_mut((3 * n, 0), (1, 3)).copy_from(&(pan_direction.transpose() * gauge_weight));
    a.view_mut((3 * n + 1, 3), (1, 3)).copy_from(&(tilt_direction.transpose() * gauge_weight));
    let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
    let v = |i: usize| Vector3::new(x[i], x[i + 1], x[i + 2]);
    Some(Model { pan_direction: *pan_direction, pan_point: v(0), tilt_direction: *tilt_direction, tilt_point: v(3), zero: Isometry3::from_parts(Translation3::from(v(6)), *zero) }.canonical())
}

/// Fit the kinematics to tracked poses (module doc: model, gauge, initial guess,
/// refusals).
pub fn calibrate_kinematics(observations: &[KinematicsObservation], config: &KinematicsConfig) -> Result<KinematicsFit, CalibrateError> {
    check_input(observations, config)?;
    let degenerate = |reason: &str| CalibrateError::DegenerateMotion { reason: reason.to_string() };
    let (pan_direction, tilt_direction, zero) = initial_rotations(observations).ok_or_else(|| degenerate("no relative rotation about the tilt axis to start from"))?;
    let mut model = initial_translations(&pan_direction, &tilt_direction, &zero, observations, config).ok_or_else(|| degenerate("the initial translations have no solution"))?;

    let mut r = residuals(&model, observations, config);
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < config.max_iterations {
        iterations += 1;
        let j = jacobian(&model, observations, config);
        let h: SMatrix<f64, PARAMS, PARAMS> = SMatrix::from_iterator((j.transpose() * &j).iter().copied());
        let g: SVector<f64, PARAMS> = SVector::from_iterator((j.transpose() * &r).iter().copied());
        let mut accepted = false;
        while lambda < 1e12 {
            let mut damped = h;
            for i in 0..PARAMS {
                damped[(i, i)] += lambda * h[(i, i)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| -c.solve(&g)) else {
                lambda *= 10.0;
                continue;
            };
            let candidate = model.perturbed(&step).canonical();
            let candidate_r = residuals(&candidate, observations, config);
            let candidate_cost = candidate_r.norm_squared();
            if candidate_cost.is_finite() && candidate_cost <= cost {
                let decrease = cost - candidate_cost;
                (model, r, cost) = (candidate, candidate_r, candidate_cost);
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
                if decrease <= 1e-12 * cost.max(1e-300) || step.amax() < 1e-12 {
                    converged = true;
                }
                break;
            }
            lambda *= 4.0;
        }
        // No step lowers the cost however short: a minimum (to rounding).
        if !accepted || converged {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(CalibrateError::NotConverged {
            quantity: "pan/tilt kinematics",
            iterations,
            reason: format!("still lowering the cost (χ² {cost:.6e}) at the iteration limit"),
        });
    }

    // Identifiability at the solution: the column-scaled normal matrix must be regular.
    let j = jacobian(&model, observations, config);
    let h = j.transpose() * &j;
    let scale = DVector::from_iterator(PARAMS, (0..PARAMS).map(|i| h[(i, i)].max(1e-300).sqrt().recip()));
    let scaled = DMatrix::from_fn(PARAMS, PARAMS, |a, b| h[(a, b)] * scale[a] * scale[b]);
    let smallest = scaled.clone().symmetric_eigenvalues().min();
    if smallest.is_nan() || smallest <= DEGENERATE_EIGENVALUE {
        return Err(degenerate("the poses leave a combination of the axes' lines and the board's zero pose undetermined (move the two axes independently, each over several angles)"));
    }
    let dof = (6 * observations.len()).saturating_sub(PARAMS).max(1) as f64;
    let variance_scale = cost / dof;
    let covariance = scaled.try_inverse().map(|inv| DMatrix::from_fn(PARAMS, PARAMS, |a, b| inv[(a, b)] * scale[a] * scale[b] * variance_scale));
    let sigma = |a: usize| covariance.as_ref().map_or(f64::INFINITY, |c| c[(a, a)].max(c[(a + 1, a + 1)]).max(0.0).sqrt());

    let kinematics = model.kinematics();
    kinematics.validate().map_err(|f| CalibrateError::Unphysical { quantity: "pan/tilt kinematics", reason: f.to_string() })?;
    let point = Point3::from(config.board_point_m);
    let per_pose: Vec<PoseResidual> = observations.iter().map(|o| pose_residual(&model.world_from_board(o.pan_rad, o.tilt_rad), &o.world_from_board, &point)).collect();
    let rms = |f: fn(&PoseResidual) -> f64| (per_pose.iter().map(|p| f(p).powi(2)).sum::<f64>() / per_pose.len() as f64).sqrt();
    Ok(KinematicsFit {
        kinematics,
        rotation_rms_rad: rms(|p| p.rotation_rad),
        translation_rms_m: rms(|p| p.translation_m),
        residuals: per_pose,
        iterations,
        pan_axis_direction_sigma_rad: sigma(0),
        tilt_axis_direction_sigma_rad: sigma(4),
        pan_axis_point_sigma_m: sigma(2),
        tilt_axis_point_sigma_m: sigma(6),
    })
}
