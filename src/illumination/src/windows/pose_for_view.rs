//! The pan/tilt angles for a view: camera `c` (fixed in `W`) must see the object's
//! reference point `o_B` from board direction `ω_o` — the unit vector from the object
//! toward the camera, in the board frame:
//!
//! ```text
//! R(θ)ᵀ · normalise(c − (R(θ) o_B + t(θ))) = ω_o,    (R, t)(θ) = world_from_board(pan, tilt)
//! ```
//!
//! Two equations (a unit vector) in two unknowns. Without the axis offsets the object
//! stays put and this is Paden–Kahan's subproblem 2 (two rotations taking one vector to
//! another), solved exactly: `R(θ) = Rot(w₁, θ_pan) Rot(w₂, θ_tilt) R₀` with `w₁` the pan
//! axis and `w₂ = R₀ · tilt axis`, so `Rot(w₁, θ₁) Rot(w₂, θ₂) p = q` for `p = R₀ ω_o` and
//! `q` the direction to the camera at zero. Its (up to two) solutions start a
//! Gauss–Newton iteration on the full kinematics, axis offsets and encoder offsets
//! included. Angles repeat every 2π, so every solution is tried at each turn that the
//! limits allow; of those inside, the one nearest home (smallest |pan| + |tilt|) wins.

use super::error::{unit_or_err, WindowsError};
use nalgebra::{Isometry3, Matrix2, Point3, Vector2, Vector3};
use std::f64::consts::{PI, TAU};
use vilcap_scene::calibration::PanTiltKinematics;
use vilcap_scene::PanTiltSpec;

/// A pose is found when the camera's direction is within this of the view.
pub const POSE_TOLERANCE_RAD: f64 = 1e-9;
const MAX_ITERATIONS: usize = 50;
const DIFFERENCE_STEP_RAD: f64 = 1e-6;
const MAX_STEP_RAD: f64 = 0.5;

/// The angles a unit may be commanded to (encoder readings, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanTiltLimits {
    pub pan_min_rad: f64,
    pub pan_max_rad: f64,
    pub tilt_min_rad: f64,
    pub tilt_max_rad: f64,
}

impl PanTiltLimits {
    /// The rig file's `[pan_tilt]` limits (degrees there).
    pub fn from_spec(spec: &PanTiltSpec) -> PanTiltLimits {
        PanTiltLimits {
            pan_min_rad: spec.pan_min_deg.to_radians(),
            pan_max_rad: spec.pan_max_deg.to_radians(),
            tilt_min_rad: spec.tilt_min_deg.to_radians(),
            tilt_max_rad: spec.tilt_max_deg.to_radians(),
        }
    }

    /// The worst limit that `(pan, tilt)` passes, if any.
    pub fn violation(&self, pan_rad: f64, tilt_rad: f64) -> Option<LimitViolation> {
        [
            (Limit::PanMin, pan_rad, self.pan_min_rad, self.pan_min_rad - pan_rad),
            (Limit::PanMax, pan_rad, self.pan_max_rad, pan_rad - self.pan_max_rad),
            (Limit::TiltMin, tilt_rad, self.tilt_min_rad, self.tilt_min_rad - tilt_rad),
            (Limit::TiltMax, tilt_rad, self.tilt_max_rad, tilt_rad - self.tilt_max_rad),
        ]
        .into_iter()
        .filter(|l| l.3 > 0.0)
        .max_by(|a, b| a.3.total_cmp(&b.3))
        .map(|(limit, angle_rad, limit_rad, _)| LimitViolation { limit, angle_rad, limit_rad })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    PanMin,
    PanMax,
    TiltMin,
    TiltMax,
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Limit::PanMin => "pan minimum (pan_min_deg)",
            Limit::PanMax => "pan maximum (pan_max_deg)",
            Limit::TiltMin => "tilt minimum (tilt_min_deg)",
            Limit::TiltMax => "tilt maximum (tilt_max_deg)",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitViolation {
    pub limit: Limit,
    pub angle_rad: f64,
    pub limit_rad: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    #[error(transparent)]
    Input(#[from] WindowsError),
    #[error("the camera is at the object's reference point ({distance_m} m from it)")]
    CameraAtObject { distance_m: f64 },
    #[error("no pan/tilt of this unit makes the camera see the object from this view (closest: {:.2}° off)", .residual_rad.to_degrees())]
    Unreachable { residual_rad: f64 },
    #[error("the view needs {:.2}° past the {} of {:.2}°", (.0.angle_rad - .0.limit_rad).abs().to_degrees(), .0.limit, .0.limit_rad.to_degrees())]
    OutOfLimits(LimitViolation),
}

/// Where the unit must go for a view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewPose {
    pub pan_rad: f64,
    pub tilt_rad: f64,
    pub world_from_board: Isometry3<f64>,
    /// Angle between the camera's direction at this pose and the view.
    pub residual_rad: f64,
}

struct Problem<'a> {
    kinematics: &'a PanTiltKinematics,
    camera_m: Point3<f64>,
    reference_board_m: Point3<f64>,
    view: Vector3<f64>,
}

impl Problem<'_> {
    fn residual(&self, theta: &Vector2<f64>) -> Option<Vector3<f64>> {
        let pose = self.kinematics.world_from_board(theta.x, theta.y);
        let to_camera = (self.camera_m - pose * self.reference_board_m).try_normalize(1e-12)?;
        Some(pose.rotation.inverse() * to_camera - self.view)
    }

    /// Gauss–Newton from `start`; the angles and the residual angle reached.
    fn refine(&self, start: Vector2<f64>) -> Option<(Vector2<f64>, f64)> {
        let mut theta = start;
        for _ in 0..MAX_ITERATIONS {
            let f = self.residual(&theta)?;
            if f.norm() < 1e-15 {
                break;
            }
            let column = |k: usize| -> Option<Vector3<f64>> {
                let mut step = Vector2::zeros();
                step[k] = DIFFERENCE_STEP_RAD;
                Some((self.residual(&(theta + step))? - self.residual(&(theta - step))?) / (2.0 * DIFFERENCE_STEP_RAD))
            };
            let (j0, j1) = (column(0)?, column(1)?);
            let jtj = Matrix2::new(j0.dot(&j0), j0.dot(&j1), j1.dot(&j0), j1.dot(&j1));
            let damped = jtj + Matrix2::identity() * (1e-12 * jtj.trace());
            let mut delta = -damped.try_inverse()? * Vector2::new(j0.dot(&f), j1.dot(&f));
            if delta.norm() > MAX_STEP_RAD {
                delta *= MAX_STEP_RAD / delta.norm();
            }
            theta += delta;
            if delta.norm() < 1e-15 {
                break;
            }
        }
        let chord = self.residual(&theta)?.norm();
        Some((theta, 2.0 * (chord / 2.0).min(1.0).asin()))
    }
}

/// The angle turning `u` onto `v` about unit `w` (subproblem 1).
fn turn_angle(w: &Vector3<f64>, u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    let (u, v) = (u - w * w.dot(u), v - w * w.dot(v));
    w.dot(&u.cross(&v)).atan2(u.dot(&v))
}

/// Mechanical angles `(θ₁, θ₂)` with `Rot(w₁, θ₁) Rot(w₂, θ₂) p = q` (subproblem 2; module
/// doc), unit vectors throughout; the closest approach when there is no exact solution.
fn two_turns(w1: &Vector3<f64>, w2: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> Vec<(f64, f64)> {
    let c = w1.dot(w2);
    let alpha = (c * w2.dot(p) - w1.dot(q)) / (c * c - 1.0);
    let beta = (c * w1.dot(q) - w2.dot(p)) / (c * c - 1.0);
    let cross = w1.cross(w2);
    let gamma_squared = (1.0 - alpha * alpha - beta * beta - 2.0 * alpha * beta * c) / cross.norm_squared();
    let gammas = if gamma_squared > 0.0 { vec![gamma_squared.sqrt(), -gamma_squared.sqrt()] } else { vec![0.0] };
    gammas
        .into_iter()
        .map(|g| {
            let z = w1 * alpha + w2 * beta + cross * g;
            (turn_angle(w1, &z, q), turn_angle(w2, p, &z))
        })
        .collect()
}

fn wrap(angle_rad: f64) -> f64 {
    let a = (angle_rad + PI).rem_euclid(TAU) - PI;
    if a <= -PI {
        a + TAU
    } else {
        a
    }
}

/// The pose for view `view_board` (module doc), inside `limits`, or why not.
pub fn pose_for_view(
    kinematics: &PanTiltKinematics,
    limits: &PanTiltLimits,
    camera_position_m: &Point3<f64>,
    reference_point_board_m: &Point3<f64>,
    view_board: &Vector3<f64>,
) -> Result<ViewPose, PoseError> {
    kinematics.validate().map_err(|f| WindowsError::invalid("kinematics", f.to_string()))?;
    for (field, lo, hi) in [("limits.pan_min_rad", limits.pan_min_rad, limits.pan_max_rad), ("limits.tilt_min_rad", limits.tilt_min_rad, limits.tilt_max_rad)] {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(WindowsError::invalid(field, format!("minimum {lo} is not below maximum {hi}")).into());
        }
    }
    let view = unit_or_err(view_board, "view_board")?;
    let problem = Problem { kinematics, camera_m: *camera_position_m, reference_board_m: *reference_point_board_m, view };
    let (pan_offset, tilt_offset) = (kinematics.pan_encoder_offset_rad, kinematics.tilt_encoder_offset_rad);
    let at_zero = kinematics.world_from_board(pan_offset, tilt_offset);
    let to_camera = camera_position_m - at_zero * reference_point_board_m;
    if to_camera.norm() < 1e-6 {
        return Err(PoseError::CameraAtObject { distance_m: to_camera.norm() });
    }
    let r0 = at_zero.rotation;
    let w1 = Vector3::from(kinematics.pan_axis_direction_world).normalize();
    let w2 = r0 * Vector3::from(kinematics.tilt_axis_direction_board).normalize();
    let starts = two_turns(&w1, &w2, &(r0 * view), &to_camera.normalize());

    let mut solutions = Vec::new();
    let mut closest_rad = f64::INFINITY;
    for (pan_mech, tilt_mech) in starts {
        let Some((theta, residual_rad)) = problem.refine(Vector2::new(pan_mech + pan_offset, tilt_mech + tilt_offset)) else { continue };
        closest_rad = closest_rad.min(residual_rad);
        if residual_rad < POSE_TOLERANCE_RAD {
            solutions.push((wrap(theta.x), wrap(theta.y), residual_rad));
        }
    }
    if solutions.is_empty() {
        return Err(PoseError::Unreachable { residual_rad: closest_rad });
    }
    let turns = |a: f64| (-2..=2).map(move |k| a + TAU * k as f64);
    let candidates: Vec<(f64, f64, f64)> =
        solutions.iter().flat_map(|&(p, t, r)| turns(p).flat_map(move |p| turns(t).map(move |t| (p, t, r)))).collect();
    let best_inside = candidates
        .iter()
        .filter(|(p, t, _)| limits.violation(*p, *t).is_none())
        .min_by(|a, b| (a.0.abs() + a.1.abs()).total_cmp(&(b.0.abs() + b.1.abs())));
    match best_inside {
        Some(&(pan_rad, tilt_rad, residual_rad)) => {
            Ok(ViewPose { pan_rad, tilt_rad, world_from_board: kinematics.world_from_board(pan_rad, tilt_rad), residual_rad })
        }
        None => {
            let excess = |v: &LimitViolation| (v.angle_rad - v.limit_rad).abs();
            let nearest = candidates.iter().filter_map(|(p, t, _)| limits.violation(*p, *t)).min_by(|a, b| excess(a).total_cmp(&excess(b)));
            // Every candidate is outside the limits here, so `nearest` exists.
            Err(nearest.map_or(PoseError::Unreachable { residual_rad: closest_rad }, PoseError::OutOfLimits))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use vilcap_scene::calibration::Pose;

    fn wide() -> PanTiltLimits {
        PanTiltLimits { pan_min_rad: -PI, pan_max_rad: PI, tilt_min_rad: -PI, tilt_max_rad: PI }
    }

    /// A unit with offset, skewed axes and encoder offsets (like the twin's, only worse).
    fn offset_kinematics() -> PanTiltKinematics {
        let a = 0.3_f64.to_radians();
        PanTiltKinematics {
            pan_axis_direction_world: [0.01, -0.02, 1.0],
            pan_axis_point_world_m: [0.003, -0.002, 0.0],
            tilt_axis_direction_board: [a.cos(), 0.0, a.sin()],
            tilt_axis_point_board_m: [0.002, 0.001, -0.05],
            world_from_board_at_zero: Pose { rotation_wxyz: [1.0, 0.0, 0.0, 0.0], translation_m: [0.001, 0.0, 0.01] },
            pan_encoder_offset_rad: 0.02,
            tilt_encoder_offset_rad: -0.01,
            ..PanTiltKinematics::ideal()
        }
    }

    /// The view a camera has at given angles, computed directly from the kinematics.
    fn view_at(k: &PanTiltKinematics, camera: &Point3<f64>, o: &Point3<f64>, pan: f64, tilt: f64) -> Vector3<f64> {
        let pose = k.world_from_board(pan, tilt);
        pose.rotation.inverse() * (camera - pose * o).normalize()
    }

    proptest! {
        // No regression files: this crate's folder is not the place for them.
        #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]
        #[test]
        fn any_view_the_unit_can_take_is_found_again(pan in -2.5f64..2.5, tilt in -1.2f64..1.2, ideal in any::<bool>()) {
            let k = if ideal { PanTiltKinematics::ideal() } else { offset_kinematics() };
            let camera = Point3::new(0.1, 0.9, -0.4);
            let o = Point3::new(0.0, 0.0, 0.05);
            let view = view_at(&k, &camera, &o, pan, tilt);
            let pose = pose_for_view(&k, &wide(), &camera, &o, &view).unwrap();
            // The angles found may be another branch; what matters is that they give the view.
            let reached = view_at(&k, &camera, &o, pose.pan_rad, pose.tilt_rad);
            // The chord, not `angle` (acos loses half the digits near 0).
            prop_assert!((reached - view).norm() < 1e-9, "{} off", (reached - view).norm());
            prop_assert!(wide().violation(pose.pan_rad, pose.tilt_rad).is_none());
        }
    }

    #[test]
    fn a_view_past_the_tilt_limit_says_which_limit() {
        let k = offset_kinematics();
        let camera = Point3::new(0.0, 1.0, 0.0);
        let o = Point3::new(0.0, 0.0, 0.05);
        // Looking at the board from straight above needs the board tipped ~90° toward the camera.
        let limits = PanTiltLimits { pan_min_rad: -0.5, pan_max_rad: 0.5, tilt_min_rad: -0.3, tilt_max_rad: 0.3 };
        match pose_for_view(&k, &limits, &camera, &o, &Vector3::z()) {
            Err(PoseError::OutOfLimits(v)) => {
                assert!(matches!(v.limit, Limit::TiltMin | Limit::TiltMax), "{v:?}");
                assert!((v.angle_rad.abs() - PI / 2.0).abs() < 0.1, "{v:?}");
            }
            other => panic!("{other:?}"),
        }
        // Seen from behind needs pan ≈ π, outside ±0.5.
        let behind = view_at(&k, &camera, &o, PI, 0.0);
        match pose_for_view(&k, &limits, &camera, &o, &behind) {
            Err(e @ PoseError::OutOfLimits(LimitViolation { limit: Limit::PanMin | Limit::PanMax, .. })) => {
                assert!(e.to_string().contains("pan"), "{e}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_wrapped_pan_inside_the_limits_is_used() {
        // Limits 100°..300° of pan: the view at pan −120° is reached at +240°.
        let k = PanTiltKinematics::ideal();
        let camera = Point3::new(0.0, 1.0, 0.0);
        let o = Point3::new(0.0, 0.0, 0.0);
        let limits = PanTiltLimits { pan_min_rad: 100f64.to_radians(), pan_max_rad: 300f64.to_radians(), tilt_min_rad: -0.2, tilt_max_rad: 0.2 };
        let view = view_at(&k, &camera, &o, -120f64.to_radians(), 0.1);
        let pose = pose_for_view(&k, &limits, &camera, &o, &view).unwrap();
        assert!((pose.pan_rad - 240f64.to_radians()).abs() < 1e-9 && (pose.tilt_rad - 0.1).abs() < 1e-9, "{pose:?}");
    }

    #[test]
    fn bad_input_is_refused() {
        let k = PanTiltKinematics::ideal();
        let o = Point3::origin();
        assert!(matches!(pose_for_view(&k, &wide(), &o, &o, &Vector3::z()), Err(PoseError::CameraAtObject { .. })));
        let e = pose_for_view(&k, &wide(), &Point3::new(0.0, 1.0, 0.0), &o, &Vector3::zeros()).unwrap_err();
        assert!(e.to_string().starts_with("view_board"), "{e}");
    }
}
