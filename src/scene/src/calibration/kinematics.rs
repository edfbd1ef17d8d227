//! Pan/tilt kinematics: where the board is for given encoder readings.
//!
//! Convention. The pan axis is fixed in the rig frame `W`; the tilt axis rides on the
//! pan stage and is fixed in the board frame `B` (the board sits on the tilt stage).
//! Each axis is a line: a direction (normalised on use) through a point. Rotations
//! follow the right-hand rule about the stated direction. With mechanical angles
//! `θ_pan = pan_rad − pan_encoder_offset_rad`, `θ_tilt = tilt_rad − tilt_encoder_offset_rad`:
//!
//! ```text
//! world_from_board(pan, tilt) = Rot_W(pan axis, θ_pan) · world_from_board_at_zero · Rot_B(tilt axis, θ_tilt)
//! ```
//!
//! where `Rot(line, θ)` turns about that line (not about the origin), so the board's
//! centre moves with every move, as a real unit's does. Angles are radians.

use super::error::{all_finite, check_version, finite, Fault};
use super::pose::Pose;
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

pub const KINEMATICS_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanTiltKinematics {
    pub format_version: u32,
    pub pan_axis_direction_world: [f64; 3],
    pub pan_axis_point_world_m: [f64; 3],
    pub tilt_axis_direction_board: [f64; 3],
    pub tilt_axis_point_board_m: [f64; 3],
    /// The board's pose at mechanical zero of both axes.
    pub world_from_board_at_zero: Pose,
    /// Encoder reading at mechanical zero.
    pub pan_encoder_offset_rad: f64,
    pub tilt_encoder_offset_rad: f64,
}

fn turn_about(direction: &[f64; 3], point_m: &[f64; 3], angle_rad: f64) -> Isometry3<f64> {
    let axis = Unit::new_normalize(Vector3::from(*direction));
    let q = Vector3::from(*point_m);
    let rotation = UnitQuaternion::from_axis_angle(&axis, angle_rad);
    // x ↦ q + R (x − q)
    Isometry3::from_parts(Translation3::from(q - rotation * q), rotation)
}

impl PanTiltKinematics {
    /// Axes through the origin of `W` (pan along `W`'s z) and of `B` (tilt along x),
    /// the board at the origin at zero, no encoder offsets.
    pub fn ideal() -> PanTiltKinematics {
        PanTiltKinematics {
            format_version: KINEMATICS_FORMAT_VERSION,
            pan_axis_direction_world: [0.0, 0.0, 1.0],
            pan_axis_point_world_m: [0.0; 3],
            tilt_axis_direction_board: [1.0, 0.0, 0.0],
            tilt_axis_point_board_m: [0.0; 3],
            world_from_board_at_zero: Pose::IDENTITY,
            pan_encoder_offset_rad: 0.0,
            tilt_encoder_offset_rad: 0.0,
        }
    }

    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, KINEMATICS_FORMAT_VERSION, "pan/tilt kinematics")?;
        for (key, v) in [("pan_axis_direction_world", &self.pan_axis_direction_world), ("tilt_axis_direction_board", &self.tilt_axis_direction_board)] {
            all_finite(key, v)?;
            let norm = Vector3::from(*v).norm();
            if !(norm > 1e-9) {
                return Err(Fault::invalid(key, "an axis direction cannot be zero"));
            }
        }
        all_finite("pan_axis_point_world_m", &self.pan_axis_point_world_m)?;
        all_finite("tilt_axis_point_board_m", &self.tilt_axis_point_board_m)?;
        self.world_from_board_at_zero.validate().map_err(|f| f.under("world_from_board_at_zero"))?;
        finite("pan_encoder_offset_rad", self.pan_encoder_offset_rad)?;
        finite("tilt_encoder_offset_rad", self.tilt_encoder_offset_rad)?;
        if self.non_orthogonality_rad().abs() > std::f64::consts::FRAC_PI_4 {
            return Err(Fault::invalid("tilt_axis_direction_board", "tilt axis is more than 45° from perpendicular to the pan axis"));
        }
        Ok(())
    }

    /// The board's pose in `W` for encoder readings `pan_rad`, `tilt_rad`.
    pub fn world_from_board(&self, pan_rad: f64, tilt_rad: f64) -> Isometry3<f64> {
        let pan = turn_about(&self.pan_axis_direction_world, &self.pan_axis_point_world_m, pan_rad - self.pan_encoder_offset_rad);
        let tilt = turn_about(&self.tilt_axis_direction_board, &self.tilt_axis_point_board_m, tilt_rad - self.tilt_encoder_offset_rad);
        pan * self.world_from_board_at_zero.to_isometry() * tilt
    }

    /// How far the axes are from perpendicular at zero (angle between them − 90°), signed
    /// positive when they lean toward each other's direction.
    pub fn non_orthogonality_rad(&self) -> f64 {
        let pan = Vector3::from(self.pan_axis_direction_world).normalize();
        let tilt = self.world_from_board_at_zero.to_isometry().rotation * Vector3::from(self.tilt_axis_direction_board).normalize();
        std::f64::consts::FRAC_PI_2 - pan.dot(&tilt).clamp(-1.0, 1.0).acos()
    }

    /// The tilt axis's point in `W` at zero (for drawing and checks).
    pub fn tilt_axis_point_world_at_zero_m(&self) -> Point3<f64> {
        self.world_from_board_at_zero.to_isometry() * Point3::from(self.tilt_axis_point_board_m)
    }
}
