//! The projector compositing, on the CPU: the reference that `shaders/compose.wgsl`
//! must match, step for step and in f32 (image-formation.md, Driving the projector):
//!
//! for projector pixel `p` with 3-D screen point `s(p)` and pose `(R_t, o_t)`:
//! `r = normalise(s(p) − o_t)`, probe direction `R_env R_tᵀ r`, the probe averaged over
//! the pixel's solid angle `|A(p)·r| / |s(p) − o_t|²` (`A` its footprint's area vector),
//! `q = S_l M⁻¹ C · value / G(p)` in projector primaries (full drive = 1), the HDR
//! split of `q` from its own level down, and the drive of the frame's level for the
//! pixel's region — or 0 where the window mask or the screen says so.

mod centred_screen;
mod compare;
mod cpu;
mod direction;
mod frame;
mod light;
mod mips;
mod region_scales;
mod screen_pixels;

#[cfg(test)]
mod tests;

pub use centred_screen::centred_screen;
pub use compare::max_error_steps;
pub use cpu::{compose_frame, level_occupancy, pixel_probe_value, ComposedFrame, LevelOccupancy};
pub use direction::{latlong_uv_f32, row_solid_angle_sr_f32};
pub use frame::{ComposeError, ComposeSetup, FramePose, RegionColour};
pub use light::{level_light, LevelLight, LightSamples, ScreenLight};
pub use mips::{MipLevel, ProbeMips};
pub use region_scales::white_region_scales;
pub use screen_pixels::{RegionGrid, ScreenPixels};
