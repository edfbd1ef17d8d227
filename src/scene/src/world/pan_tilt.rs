//! `[world.pan_tilt]`: the pan/tilt unit's mechanics as the twin builds it. Limits,
//! speeds and the backlash approach stay in `[pan_tilt]`; this is what a real unit
//! does beyond them.
//!
//! Geometry at pan = tilt = 0: the board frame `B` is parallel to `W` with its origin
//! at `board_origin_at_zero_m`. The pan axis runs along `pan_axis_direction` through
//! `pan_axis_point_m` (in `W`); the tilt axis through `pan_axis_point_m +
//! tilt_axis_offset_m`, along +x turned by `axis_non_orthogonality_deg` toward +z:
//!
//! ```text
//! tilt direction = (cos a, 0, sin a),   a = axis_non_orthogonality_deg
//! world_from_board(pan, tilt) = Rot_W(pan axis, pan) · T(board_origin_at_zero_m) · Rot_B(tilt axis, tilt)
//! ```
//!
//! (calibration/kinematics.rs's convention, so [`PanTiltPhysics::kinematics`] hands the
//! twin a `PanTiltKinematics`).

use crate::calibration::{PanTiltKinematics, Pose, KINEMATICS_FORMAT_VERSION};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PanTiltPhysics {
    pub pan_axis_point_m: [f64; 3],
    pub pan_axis_direction: [f64; 3],
    pub tilt_axis_offset_m: [f64; 3],
    pub board_origin_at_zero_m: [f64; 3],
    /// Tilt axis off perpendicular to the pan axis; |a| < 45°.
    pub axis_non_orthogonality_deg: f64,
    /// Encoder resolution (0: continuous).
    pub encoder_step_deg: f64,
    /// Play in the gears: the reached angle lags the commanded one by up to this.
    pub backlash_deg: f64,
    /// Oscillation after a move, decaying over `settle_secs`.
    pub vibration_amplitude_deg: f64,
    pub vibration_frequency_hz: f64,
    pub settle_secs: f64,
}

impl Default for PanTiltPhysics {
    fn default() -> Self {
        PanTiltPhysics {
            pan_axis_point_m: [0.0; 3],
            pan_axis_direction: [0.0, 0.0, 1.0],
            tilt_axis_offset_m: [0.0; 3],
            board_origin_at_zero_m: [0.0; 3],
            axis_non_orthogonality_deg: 0.0,
            encoder_step_deg: 0.0,
            backlash_deg: 0.0,
            vibration_amplitude_deg: 0.0,
            vibration_frequency_hz: 0.0,
            settle_secs: 0.0,
        }
    }
}

impl PanTiltPhysics {
    pub fn axis_non_orthogonality_rad(&self) -> f64 {
        self.axis_non_orthogonality_deg.to_radians()
    }
    pub fn encoder_step_rad(&self) -> f64 {
        self.encoder_step_deg.to_radians()
    }
    pub fn backlash_rad(&self) -> f64 {
        self.backlash_deg.to_radians()
    }
    pub fn vibration_amplitude_rad(&self) -> f64 {
        self.vibration_amplitude_deg.to_radians()
    }

    /// The module doc's geometry as calibration kinematics (no encoder offsets).
    pub fn kinematics(&self) -> PanTiltKinematics {
        let a = self.axis_non_orthogonality_rad();
        let tilt_point_world: [f64; 3] = std::array::from_fn(|k| self.pan_axis_point_m[k] + self.tilt_axis_offset_m[k]);
        PanTiltKinematics {
            format_version: KINEMATICS_FORMAT_VERSION,
            pan_axis_direction_world: self.pan_axis_direction,
            pan_axis_point_world_m: self.pan_axis_point_m,
            tilt_axis_direction_board: [a.cos(), 0.0, a.sin()],
            // B is parallel to W at zero: a point's B coordinates are its W ones less B's origin.
            tilt_axis_point_board_m: std::array::from_fn(|k| tilt_point_world[k] - self.board_origin_at_zero_m[k]),
            world_from_board_at_zero: Pose { rotation_wxyz: [1.0, 0.0, 0.0, 0.0], translation_m: self.board_origin_at_zero_m },
            pan_encoder_offset_rad: 0.0,
            tilt_encoder_offset_rad: 0.0,
        }
    }
}
