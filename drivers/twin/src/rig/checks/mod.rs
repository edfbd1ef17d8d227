//! The rig renderer's figures: each a public function returning the measured value with
//! its bound, and a unit test asserting it (tests.rs).

mod board;
mod form_factor;
mod interwall;
mod mirror;
mod reference;
mod room;
mod timing;

pub use board::{board_bounce_check, board_world, BoardBounceCheck, BOARD_BOUNCE_BOUND_REL};
pub use form_factor::{form_factor_check, polygon_irradiance, FormFactorCheck, FORM_FACTOR_BOUND_REL};
pub use interwall::{corner_world, interwall_check, InterwallCheck, INTERWALL_BOUND_REL};
pub use mirror::{mirror_reflection_check, specular_point, MirrorCheck, MIRROR_FLUX_BOUND_REL, MIRROR_POSITION_BOUND_PX};
pub use reference::{render_vs_reference_check, ReferenceCheck, ReferenceCase, REFERENCE_BOUND_REL, REFERENCE_BOUND_SIGMA};
pub use room::{room_check, RoomCheck, ROOM_BOUND_REL};
pub use timing::{frame_timing, frame_timing_with_fov, FrameTiming};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Rz(yaw) · Rx(pitch) with a translation: the test poses.
pub(crate) fn pose(pitch_rad: f64, yaw_rad: f64, t_m: [f64; 3]) -> Isometry3<f64> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad) * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch_rad);
    Isometry3::from_parts(Translation3::new(t_m[0], t_m[1], t_m[2]), r)
}
