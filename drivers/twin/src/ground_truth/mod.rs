//! Ground truth: the object under the probe as a DISTANT light, no rig (references 2
//! and 3 of image-formation.md: "restricted" with a direction mask, "full" without).
//!
//! Per pixel: primary ray → closest hit x → direct light only (path depth 1: no
//! bounces off the object, no board, no room), with self-shadowing by the BVH:
//!
//! ```text
//! L_o(x, ω_o) = Σ_cells L_cell · f(x, ω̂_cell, ω_o) · ∫_cell (n·ω) dω · V(x, ω̂_cell)
//! ```
//!
//! The estimator (light_grid.rs, shade.rs): the probe is box-filtered onto a lat-long
//! grid of `2h × h` cells (exact overlap weights, so every texel counts and a sun is
//! never missed); each cell's ∫ ω dω is exact in closed form and rotated into the board
//! frame by R_envᵀ; ∫_cell (n·ω) dω = n·∫_cell ω dω is then EXACT for every cell wholly
//! above the shading horizon. Cells the horizon cuts are split 4 × 4 once in Reference
//! mode (not in Preview); cells still cut contribute max(0, n·∫ω dω) — an error of about
//! 0.35 δ² of E for cells of δ rad (5e-5 at 64 rows), tested by the furnace.
//! The BRDF and visibility are taken at the cell's mean direction (one shadow ray per
//! (sub-)cell). Deterministic: no random numbers except the seeded sub-pixel positions.
//!
//! Cost (why it is fast): bright cells are refined down to the probe's texels
//! (importance; light_grid.rs), cells are grouped in clusters culled by the shading
//! hemisphere (shade.rs), the BRDF's per-pixel factors are hoisted out of the cell loop
//! (pixel_brdf.rs), and shadow rays are skipped where no triangle reaches above the
//! tangent plane or into the direction's cone (occluders.rs). Preview instead takes
//! visibility from one orthographic depth map per light cell, rasterised once per
//! render (shadow_maps.rs), and runs its light loop in f32 over arrays (preview.rs);
//! Reference is untouched by it. Figures: furnace.rs,
//! albedo_check.rs, figures.rs (Preview, Reference error, probe convention in a mirrored
//! sphere, mirror.rs); restricted references take a direction mask (mask.rs).
//!
//! For piecewise-constant radiance and a Lambertian BRDF the sum is exact up to the
//! horizon cells, which is what the furnace figure checks.

// `!(x > 0.0)` is how these checks refuse NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod albedo_check;
mod error;
mod figures;
mod furnace;
mod light_grid;
mod mask;
mod mirror;
mod occluders;
mod options;
mod pixel_brdf;
mod preview;
mod render;
mod shade;
mod shadow_maps;
mod simd;
mod source;

#[cfg(test)]
mod figure_tests;
#[cfg(test)]
mod tests;

pub use albedo_check::{max_albedo_check, max_albedo_check_with};
pub use error::GroundTruthError;
pub use figures::{
    ground_truth_preview_rel_error, ground_truth_preview_secs, ground_truth_reference_mc_rel_error, mirror_point_m, preview_scene_camera,
    preview_scene_material, preview_scene_probe, probe_convention_check_with, probe_convention_offset_px, rms_rel_difference, PreviewAccuracy,
    PreviewTiming, ProbeConventionCheck, ReferenceError, CONVENTION_HOT_TEXEL,
};
pub use furnace::{furnace_check, furnace_check_with, FurnaceCheck, FurnaceSetup};
pub use light_grid::{cell_direction_integral, LightCell, LightCluster, LightGrid, Refinement, SPLIT};
pub use mask::LatLongMask;
pub use mirror::{MirrorReflectance, MirrorSphere};
pub use options::{Image, RenderMode, RenderOptions, Surface, DEFAULT_LIGHT_ROWS, PREVIEW_LIGHT_ROWS};
pub use preview::PreviewLights;
pub use render::{
    light_grid_for, prepare_preview_lights, render_ground_truth, render_ground_truth_scene, render_ground_truth_with_bvh, render_preview_prepared, DirectionMask, GroundTruthScene,
};
pub use source::{AnalyticSource, ProbeSource};
