//! The rig file's `[world]` as the near-field renderer's world, and the renderer the
//! twin's cameras call (`SceneRenderer`): what a dry run on the digital twin looks at.
//!
//! # From the rig file to `RigWorld` (build.rs)
//! - Screen: one panel per `ScreenSpec::planes()` (plane or corner). The renderer's
//!   reflectance is one number; a per-channel `reflectance_fraction` is its mean, the
//!   per-channel ratio folded into the rows of `M` — exact, since every screen term
//!   (`G M g(v)`, `G M leak`, flare) carries the reflectance as a factor. The
//!   texture's fine cell is `texture_scale_m`, its coarse one seven times that (the
//!   renderer's two-octave texture). Spreading: `spreading_width_m` is σ, the share
//!   spread is the renderer's default (3 %): the rig file does not state one.
//! - Projector: pose, intrinsics, response (`g` of the rig file tabulated at k/255),
//!   `M`, black level (`leak = black_level_fraction` per primary, so `L_black = G M 1 ·
//!   fraction`), flare and body box from `[world.projector]`.
//! - Cameras: `[[cameras]]` `position_m`/`forward` with `[world.cameras.<name>]`'s `up`,
//!   focal length, principal point and body box. The rig file's pixel centres are at
//!   integer + ½, the renderer's at integers: the principal point moves by ½ px.
//!   **Not rendered** (stated dry-run approximations): lens distortion (the renderer is
//!   a pinhole) and the rolling shutter. The PSF is rendered; vignetting is applied by
//!   the twin camera (`TwinCameraConfig::vignetting_at_corner`).
//! - Object: the resolved mesh (already in the board frame) and material; its
//!   reference point `o_B` is the centre of its bounding sphere.
//! - Board: `[world.board]` as a Lambertian plate — the tag grid plus `margin_m` each
//!   side, printed (`board_print.rs`: the tag36h11 cells at `ink_fraction` on card at
//!   `paper_fraction`), so the dry run's frames show the tags. It is lit by the screen, shadowed by
//!   the object, seen by the cameras, blocks the screen's light from below, and with
//!   `board_bounce` lights the object (vilcap-twin `rig/board_bounce.rs`; needs
//!   `path_depth` ≥ 2).
//! - Light paths: black level, flare and spreading follow their switches. A corner
//!   screen's walls lighting each other (`corner_interreflection`) are rendered up to
//!   `path_depth` (depth 2 is one wall lit by the other; vilcap-twin `rig/interwall.rs`),
//!   and need `path_depth` ≥ 2; on a flat screen the switch means nothing. The room
//!   (`room_bounce`, with `room_reflectance_fraction` and `room_area_m2`) is a diffuse
//!   enclosure lit by the screen (vilcap-twin `rig/room.rs`), with `path_depth − 1`
//!   reflections in it; it too needs `path_depth` ≥ 2. What the
//!   renderer does not model is **refused** with the field and the reason
//!   (`TwinWorldError::NotModelled`): `object_interreflection`. Refused rather than switched off so an image never claims light it
//!   lacks; the rig files that run on the twin state those switches off. A
//!   `path_depth` above what the switches that are on can use renders what they give.
//!   A mirror sphere on the board (`[world.sphere]`) is refused too: the renderer's
//!   sphere is fixed in the rig frame.
//! - The lamp (`lamp_warmup_secs`, `lamp_warmup_start_fraction`,
//!   `lamp_drift_fraction_per_hour`) scales all the projector's light each camera sees
//!   by its brightness at the exposure's clock time (vilcap-twin `devices::LampModel`).
//! - Of `[world.pan_tilt]` only the kinematics are used (the board's pose from the plain pan/tilt's axis
//!   angles, backlash included); its encoder step, vibration and settle are not.
//!
//! # Dry-run approximation: a decimated projector
//! Per frame the renderer's cost is the projector's pixel count (the screen radiance
//! and its spreading). `TwinRenderOptions::dry_run()` renders the world's projector at
//! 1/4 of its resolution in each axis (the same pinhole, `f` and `c` scaled: each
//! coarse pixel is exactly the footprint of a 4 × 4 block of real ones), and a pixel
//! frame is box-filtered down in light, not in drive values: per block and primary the
//! coarse drive is `g⁻¹(mean g(v))`, so each block sends the same flux as the real
//! pixels would (up to the table's rounding at the ends). Sharp pattern edges are
//! blurred to the coarse pixel; uniform frames are unchanged. `TwinRenderOptions::full()`
//! renders every projector pixel.
//!
//! # Uniform frames from one render per pose
//! For a uniform drive `v`, per camera channel c, `L_s(p)_c = S[G](p) · b_c(v)` with
//! `b(v) = (1 + k_flare) M g(v) + M leak` (radiance.rs: the flare of a uniform frame is
//! `k_flare` times its own light, spreading `S` is linear), and the camera image is
//! linear in `L_s` per channel. So a pose renders the full-white frame once and every
//! uniform frame (black, white, any grey; a blank projector is `v = 0`) is that image
//! times `b_c(v) / b_c(1)`: exact in the model, equal to a direct render to within the
//! renderer's own f32 rounding of a frame's light (≈ 2e-7 of the peak, tests.rs), and
//! the same whichever frame came first (so resumed runs equal uninterrupted ones).
//! With a frame code the flare term of `b` carries the cells' light (below); the
//! full-white render has every cell lit, so `b(1)` stays the plain one.
//!
//! # The frame code's light (code_light.rs)
//! With `[sync]`, the projector shows the frame code on cells a baffle catches before
//! the screen, onto the witness card (`[world.witness]`). The twin renders both sides:
//! - **Interception**: the cells, divided by the decimation (fractional where a cell's
//!   edge cuts a coarse pixel), are the renderer's `ProjectorConfig::intercepted`: G is
//!   0 on them (reduced on a partly covered coarse pixel), so their light never reaches
//!   the screen or the object — the full-white render already lacks it.
//! - **Flare**: the flare is a share of the mean light over all projector pixels, and
//!   the cells carry their code's drive, not the pattern's content. A uniform frame's
//!   factor is `b(v) = M g(v) + M leak + k_flare ((1 − Σ s_i) M g(v) + Σ s_i M g(d_i))`
//!   (s_i: cell i's share of the pixels); a pixel frame's cells are set to their drive
//!   at full resolution before the box filter. Manchester lights the same number of
//!   equal cells for every code, so the flare is the same whichever code is shown.
//!   Approximation: a coarse pixel that a cell's edge cuts (cells off the decimation's
//!   grid) sends its uncovered share at the block's mean light, code included — the
//!   same blur to the coarse pixel as any sharp pattern edge; the rigs' cells lie on
//!   the 4 × 4 grid, where this never happens.
//! - **Card**: after the object image, each of the camera's view cells (the whole
//!   rectangle, hiding what is behind it) shows `card_radiance_rel · (M g(d) + M leak)`
//!   per camera channel, `M` the projector's own `mixing_rel`, the leak where the black
//!   switch is on, `d` the cell's drive for the frame's code — 0 for every cell when the
//!   projector is blank or `RenderRequest::code_light` is off. Not blurred by the PSF
//!   or lit by anything else (the reading trims each cell's edges anyway).
//!
//! # Units
//! The twin's camera wants radiance in units where 1 is a white Lambertian object under
//! a full-white screen. The renderer's unit is the screen's radiance at G = 1; the
//! renderer divides by `white_reference_rel`: the radiance of a white Lambertian patch
//! at the object's reference point (pan = tilt = 0), facing the screen's irradiance,
//! under the full-white frame (mean over the camera channels, occlusion ignored).

mod board_print;
mod build;
mod code_light;
mod renderer;

pub use board_print::board_print;
pub use build::{rig_world, TwinWorldError};
pub use code_light::{code_light, CodeLight};
pub use renderer::{TwinRenderOptions, TwinRenderer};

use crate::twin_devices::TwinWorld;
use vilcap_scene::rig::RigFile;
use vilcap_scene::world::World;

/// What the twin's devices look at for `rig` and its resolved `world`: the renderer
/// (with `options`; `threads` for its rows, 0 = every core) and the world's true
/// pan/tilt kinematics and camera vignetting.
pub fn twin_world(rig: &RigFile, world: &World, options: &TwinRenderOptions, threads: usize) -> Result<TwinWorld, String> {
    let renderer = twin_renderer(rig, world, options, threads)?;
    let optics = |name: &str| world.spec.cameras.get(name);
    let vignetting = rig.cameras.iter().map(|c| optics(&c.name).map_or(0.0, |o| o.vignetting_corner_fraction)).collect();
    let kinematics = world.spec.pan_tilt.kinematics();
    let lamp = vilcap_twin::devices::LampModel {
        start_fraction: world.spec.lamp_warmup_start_fraction,
        warmup_secs: world.spec.lamp_warmup_secs,
        drift_fraction_per_hour: world.spec.lamp_drift_fraction_per_hour,
    };
    Ok(TwinWorld { renderer: std::sync::Arc::new(renderer), kinematics, vignetting_corner_fraction: vignetting, lamp })
}

/// The twin's renderer for `rig` and its resolved `world` (`twin_world` without the
/// devices' parts): the world at the decimation that divides the projector, the frame
/// code's light, each camera's PSF.
pub fn twin_renderer(rig: &RigFile, world: &World, options: &TwinRenderOptions, threads: usize) -> Result<TwinRenderer, String> {
    let mut options = options.clone();
    // The engine's projector size must divide by the decimation; fall back to the
    // largest factor that does (a stated approximation either way).
    let (w, h) = (rig.projector.width_px, rig.projector.height_px);
    options.projector_decimation = (1..=options.projector_decimation.max(1)).rev().find(|d| w % d == 0 && h % d == 0).unwrap_or(1);
    options.render.threads = threads;
    let rig_world = rig_world(rig, world, options.projector_decimation).map_err(|e| e.to_string())?;
    let code = code_light(rig, world).map_err(|e| e.to_string())?;
    let optics = |name: &str| world.spec.cameras.get(name);
    let psf: Vec<f64> = rig.cameras.iter().map(|c| optics(&c.name).map_or(0.0, |o| o.psf_sigma_px)).collect();
    let o = world.spec.pan_tilt.kinematics().world_from_board(0.0, 0.0) * nalgebra::Point3::from(world.object_bounds.centre_m);
    TwinRenderer::new(rig_world, code, &options, &psf, (w, h), [o.x, o.y, o.z]).map_err(|e| format!("rig {}: {e}", rig.name))
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod code_tests;
