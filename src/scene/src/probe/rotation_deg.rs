//! A user's rotation of the environment in degrees (yaw, pitch, roll), as the one
//! [`EnvRotation`] the rest of vilcap uses. Degrees exist only at this interface;
//! they become radians here.
//!
//! Meaning: the environment, as seen in the board frame, is turned first by `yaw`
//! about +z (counter-clockwise seen from above: the same sense as
//! [`EnvRotation::spin`]), then by `pitch` about +y, then by `roll` about +x — each by
//! the right-hand rule about the fixed axes. A probe feature at probe direction `d_P`
//! is then seen from board direction `d_B = R_x(roll) R_y(pitch) R_z(yaw) d_P`, so
//! ```text
//! R_env = probe_from_board = R_z(−yaw) · R_y(−pitch) · R_x(−roll)
//! ```
//! which is EnvRotation's form `R_z(−spin) · align` with spin = yaw and
//! align = R_y(−pitch) R_x(−roll). Yaw alone is exactly `EnvRotation::spin(yaw)`.

use nalgebra::{Rotation3, Vector3};

use super::env_rotation::EnvRotation;
use super::error::{ProbeError, ProbeResult};

impl EnvRotation {
    /// The rotation of the module note above; every angle must be finite.
    pub fn from_yaw_pitch_roll_deg(yaw_deg: f64, pitch_deg: f64, roll_deg: f64) -> ProbeResult<Self> {
        for (name, value) in [("yaw_deg", yaw_deg), ("pitch_deg", pitch_deg), ("roll_deg", roll_deg)] {
            if !value.is_finite() {
                return Err(ProbeError::InvalidParameter(format!("{name} is {value}")));
            }
        }
        let (pitch_rad, roll_rad) = (pitch_deg.to_radians(), roll_deg.to_radians());
        let align = Rotation3::from_axis_angle(&Vector3::y_axis(), -pitch_rad)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), -roll_rad);
        EnvRotation::new(yaw_deg.to_radians(), align)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn yaw_alone_is_the_spin() {
        let r = EnvRotation::from_yaw_pitch_roll_deg(30.0, 0.0, 0.0).expect("finite");
        let spin = EnvRotation::spin(30f64.to_radians()).expect("finite");
        assert!(close(r.to_probe([0.3, -0.2, 0.9]), spin.to_probe([0.3, -0.2, 0.9])));
    }

    #[test]
    fn each_angle_turns_the_environment_by_the_right_hand_rule() {
        // The probe's zenith feature, pitched +90° about +y, is seen from board +x
        // (R_y(90°) takes +z to +x); rolled +90° about +x it is seen from board −y.
        let pitch = EnvRotation::from_yaw_pitch_roll_deg(0.0, 90.0, 0.0).expect("finite");
        assert!(close(pitch.to_board([0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]));
        let roll = EnvRotation::from_yaw_pitch_roll_deg(0.0, 0.0, 90.0).expect("finite");
        assert!(close(roll.to_board([0.0, 0.0, 1.0]), [0.0, -1.0, 0.0]));
    }

    #[test]
    fn the_order_is_yaw_then_pitch_then_roll_about_fixed_axes() {
        let (yaw, pitch, roll) = (40.0f64, -25.0f64, 70.0f64);
        let r = EnvRotation::from_yaw_pitch_roll_deg(yaw, pitch, roll).expect("finite");
        let d_p = [0.6, 0.0, 0.8];
        // Applied step by step, each turn about a fixed board axis.
        let turn = |axis: usize, deg: f64, v: [f64; 3]| -> [f64; 3] {
            let (s, c) = deg.to_radians().sin_cos();
            let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut out = v;
            out[i] = c * v[i] - s * v[j];
            out[j] = s * v[i] + c * v[j];
            out
        };
        let d_b = turn(0, roll, turn(1, pitch, turn(2, yaw, d_p)));
        assert!(close(r.to_board(d_p), d_b), "{:?} vs {d_b:?}", r.to_board(d_p));
        assert!(close(r.to_probe(d_b), d_p));
    }

    #[test]
    fn non_finite_angles_are_refused_by_name() {
        let err = EnvRotation::from_yaw_pitch_roll_deg(0.0, f64::NAN, 0.0).expect_err("NaN");
        assert!(err.to_string().contains("pitch_deg"), "{err}");
    }
}
