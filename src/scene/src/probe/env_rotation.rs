//! `R_env`: the rotation that takes a direction in the board frame `B` into the probe
//! frame `P` (see convention.rs and design/image-formation.md, "Frames and notation").
//!
//! ```text
//! d_P = R_env · d_B,   R_env = R_z(−spin_rad) · align
//! ```
//!
//! - `align` is any rotation from board axes to probe axes (e.g. board +y up to probe
//!   +z up); identity when the board's +z is meant to be the probe's zenith.
//! - `spin_rad` turns the environment about the probe's up axis, counter-clockwise
//!   seen from above: with `align` = identity, a feature at probe azimuth φ is seen
//!   from board azimuth φ + spin_rad. It is the one knob a user turns to place the
//!   probe's sun; it comes last so that it always turns about the true zenith.

use nalgebra::{Rotation3, Unit, Vector3};

use super::error::{ProbeError, ProbeResult};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvRotation {
    spin_rad: f64,
    align: Rotation3<f64>,
}

impl Default for EnvRotation {
    fn default() -> Self {
        EnvRotation {
            spin_rad: 0.0,
            align: Rotation3::identity(),
        }
    }
}

impl EnvRotation {
    /// A finite spin is required; `align` is a rotation by construction.
    pub fn new(spin_rad: f64, align: Rotation3<f64>) -> ProbeResult<Self> {
        if !spin_rad.is_finite() {
            return Err(ProbeError::InvalidParameter(format!("spin_rad is {spin_rad}")));
        }
        if !align.matrix().iter().all(|x| x.is_finite()) {
            return Err(ProbeError::InvalidParameter("align has non-finite entries".into()));
        }
        Ok(EnvRotation { spin_rad, align })
    }

    /// Only a spin about the up axis (board +z is the zenith).
    pub fn spin(spin_rad: f64) -> ProbeResult<Self> {
        Self::new(spin_rad, Rotation3::identity())
    }

    pub fn spin_rad(&self) -> f64 {
        self.spin_rad
    }

    pub fn align(&self) -> Rotation3<f64> {
        self.align
    }

    /// `R_env` as a matrix: probe_from_board.
    pub fn probe_from_board(&self) -> Rotation3<f64> {
        let up = Unit::new_unchecked(Vector3::z());
        Rotation3::from_axis_angle(&up, -self.spin_rad) * self.align
    }

    /// A board-frame direction in the probe frame.
    pub fn to_probe(&self, d_board: [f64; 3]) -> [f64; 3] {
        let v = self.probe_from_board() * Vector3::from(d_board);
        [v.x, v.y, v.z]
    }

    /// A probe-frame direction in the board frame (`R_envᵀ`).
    pub fn to_board(&self, d_probe: [f64; 3]) -> [f64; 3] {
        let v = self.probe_from_board().inverse() * Vector3::from(d_probe);
        [v.x, v.y, v.z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn spin_moves_a_feature_counter_clockwise_in_the_board_frame() {
        let r = EnvRotation::spin(FRAC_PI_2).expect("finite");
        // The probe's +x feature is seen from board +y after a quarter turn.
        let d_b = r.to_board([1.0, 0.0, 0.0]);
        assert!((d_b[0]).abs() < 1e-15 && (d_b[1] - 1.0).abs() < 1e-15, "{d_b:?}");
        let d_p = r.to_probe([0.0, 1.0, 0.0]);
        assert!((d_p[0] - 1.0).abs() < 1e-15, "{d_p:?}");
    }

    #[test]
    fn spin_is_about_the_probe_zenith_after_align() {
        // Board +y is up: align takes it to probe +z.
        let align = Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        let r = EnvRotation::new(1.0, align).expect("finite");
        let up = r.to_probe([0.0, 1.0, 0.0]);
        assert!((up[2] - 1.0).abs() < 1e-15, "board up must stay the zenith: {up:?}");
    }

    #[test]
    fn non_finite_spin_is_refused() {
        assert!(matches!(EnvRotation::spin(f64::NAN), Err(ProbeError::InvalidParameter(_))));
    }
}
