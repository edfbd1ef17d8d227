//! Windows, coverage and plans (image-formation.md: "Rays", "Composing windows across
//! camera positions").
//!
//! For a board view direction `ω_o` and a camera position `c`, the pan/tilt unit takes
//! the pose that makes `c` see the object's reference point `o` from `ω_o`
//! ([`pose_for_view`]). At that pose `o` sees the lit screen in a set of board
//! directions, its window ([`rasterise_window`]): `ω_B = R_tᵀ normalise(s − o_t)` for the
//! screen points `s` it sees past the occluders. Windows of one view are made disjoint on
//! a board-frame cube map ([`CubeMap`]) by giving each direction to the window where it
//! lies farthest from the edge, and each bright source whole to one window
//! ([`assign_directions`]); each camera position's directions become a projector-pixel
//! mask ([`projector_mask`]). Disjoint at `o` is not disjoint at a surface point `x`:
//! [`point_coverage`] counts, per direction, the windows that light it at `x`, and
//! reports overlap, holes, the parallax strips and the cosine-weighted lit share.
//! [`plan_views`] puts it together for a list of views and a rig ([`PlanRig`]), saying
//! for each camera position that cannot take a view why not ([`Refusal`]).
//!
//! Frames: the rig frame `W` (screen, projector, cameras), the board frame `B` (turns
//! with the unit); `world_from_board = (R_t, c_t)`. Angles in radians, lengths in metres.

// `!(x > 0.0)` is how these checks refuse NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod assign;
mod bench;
mod coverage;
mod cube_map;
mod error;
mod lit_screen;
mod mask;
mod occluders;
mod plan;
mod plan_rig;
mod pose_for_view;
mod screen_points;
mod solid_angle;
mod window;

#[cfg(test)]
mod assign_tests;
#[cfg(test)]
mod coverage_tests;
#[cfg(test)]
mod plan_tests;
#[cfg(test)]
mod test_rigs;

pub use assign::{assign_directions, Assignment, BrightSourceReport, BrightSources};
pub use bench::{window_solid_angle_figure, window_solid_angle_rel_error, WindowSolidAngleFigure, BENCH_FACE_TEXELS, WINDOW_SOLID_ANGLE_REL_ERROR_BOUND};
pub use coverage::{point_coverage, view_coverage, LitShot, PointCoverage, SurfacePoint, ViewCoverage};
pub use cube_map::{CubeMap, DirectionSet, MAX_FACE_TEXELS};
pub use error::WindowsError;
pub use lit_screen::{LitPolygon, LitScreen, ScreenHit};
pub use mask::{projector_mask, ProjectorMask};
pub use occluders::{Occluders, OrientedBox, SURFACE_TOLERANCE_M};
pub use plan::{plan_views, PlanOptions, RefusedCamera, Refusal, Shot, ViewPlan};
pub use plan_rig::{projected_screen, BoardGeometry, CameraPosition, PlanRig};
pub use pose_for_view::{pose_for_view, Limit, LimitViolation, PanTiltLimits, PoseError, ViewPose, POSE_TOLERANCE_RAD};
pub use screen_points::{ProjectedScreen, ScreenPoints, ScreenPointsFn};
pub use solid_angle::{centred_rectangle_solid_angle_sr, polygon_form_factor, polygon_solid_angle_sr, triangle_solid_angle_sr};
pub use window::{rasterise_window, Window, WindowScene};
