//! The near-field rig renderer: the screen as the light (image-formation.md, "The
//! screen as the light", "The rendering integral"), for the twin's captures and for
//! reference 1 (rig-ideal).
//!
//! # The world (`RigWorld`, frame W in metres, z up)
//! `RigWorld::default()` is a lab rig:
//! - **Screen**: one Lambertian panel 1.22 × 0.91 m in the plane y = 1 m facing −y
//!   (`ScreenConfig::flat`; `ScreenConfig::corner` gives two panels with a fold).
//!   Reflectance 0.85 ± 4 % with a seeded, piecewise-constant two-octave texture
//!   (3 mm and 21 mm cells); light spreading: 3 % of the light blurred by σ = 4 mm.
//! - **Projector**: 1024 × 768 pinhole at (0, −0.3, 0.45) m, above and behind the
//!   object, aimed at the screen centre, f = 1000 px (overscans the screen on every
//!   side; pixels that miss emit nothing). Equal flux per pixel, so keystone and
//!   fall-off come from the footprint areas: G(p) = ρ(s(p)) · Ā / A(p). Response g:
//!   2.5/255 dead zone then γ = 2.2, 2.35, 2.05 (`knee_response`, a vilcap-scene
//!   `ProjectorResponse` table); M = [[0.92, 0.18, 0.03], [0.12, 1, 0.14],
//!   [0.02, 0.11, 0.86]]; black leak 1/900, 1/1000, 1/800 of full scale (through M and
//!   G); flare 0.4 % of the frame's mean light; a 0.30 × 0.12 × 0.24 m body box.
//! - **Cameras**: `cam0` at (0.35, 0.92, −0.25) and `cam1` at (−0.35, 0.92, 0.25),
//!   1024 × 768, f = 3000 px, looking at the origin, each with a 7 × 7 × 12 cm body
//!   box that shadows the screen (for the projector) and the object (for the light).
//! - **Object**: vilcap-scene's `default_object` (9 024 triangles) with the project's
//!   BRDF (ρ = 0.55, 0.45, 0.35, F0 = 0.04, α = 0.25) in the board frame B, placed per
//!   render by `world_from_board`. Optional: a chrome `MirrorSphere` (exact conductor
//!   Fresnel, n + ik stated in `MirrorSphere::chrome`) and a Lambertian `BoardPlane`.
//!
//! # Light paths (path depth 1)
//! Modelled: screen → object/board → camera (near-field sum below, visibility against
//! the object, the sphere, the board and every body box); screen → mirror sphere →
//! camera; the screen and the boxes seen directly (the room is black). The
//! frame-dependent screen terms (black, flare, spreading) are in L_s, each with an off
//! switch. Projector → baffle: pixels named in `ProjectorConfig::intercepted` (the
//! frame code's cells, caught by the witness card) send their covered share nowhere
//! on the screen (G(p) × (1 − covered), fractional for a decimated projector's edge
//! pixels) but still count in the flare; the card itself is drawn by the twin's
//! camera renderer (vilcap's `twin_world`), not here. **Not modelled yet** (their switches in `LightPaths` exist and `validate`
//! refuses them when on): corner-wall interreflection, object interreflection, light
//! bounced by the board or the room, caustics from the sphere, and the object's or the
//! sphere's shadow on the screen in the projector's beam.
//!
//! ```text
//! L_s(p)     = S[ G(p) · M · g(v(p)) + L_black(p) + L_flare(p) ]         (radiance.rs)
//! L_o(x, ωo) = Σ_p f_r(x, ωp, ωo) L_s(p) (n·ωp)⁺ (n_s·(−ωp))⁺ A_p / r_p² · V(x, p)
//! ```
//!
//! # Files
//! - world.rs: the parameters, defaults and validation; error.rs: `RigError`.
//! - screen.rs: panels, reflectance texture, projector-pixel footprints;
//!   polygon.rs: clipping, areas.
//! - radiance.rs: L_s of a drive frame, and the rig-ideal input; spread.rs: spreading;
//!   intercept.rs: the share of each pixel a baffle catches before the screen.
//! - emitters.rs: the quadtree of flux sums (Barnes–Hut); shade.rs: the fast and the
//!   brute-force near-field sums; transport.rs: the per-pose transport cache (a
//!   fixed, visibility-tested cut per shading point with kernels and gradients; a
//!   frame is one multiply-add chain per node).
//! - scene.rs: what a ray hits at one pose; mirror.rs: the sphere's footprint
//!   integration; render.rs: camera images, the per-pose cache, PSF, threads.
//! - prepared.rs: `PreparedRig` (validated world + BVH + footprints + G);
//!   truth.rs: the true calibration; checks/: the figures.
//!
//! Units: radiance in relative camera-RGB units (`_rel`); 1 is a white pixel's screen
//! radiance at G = 1 in a camera channel with M = 1. `true_calibration` converts with
//! a stated counts-per-second factor.

// `!(x > 0.0)` is how these checks refuse NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod board_bounce;
mod emitters;
mod error;
mod intercept;
mod interwall;
mod mirror;
pub(crate) mod polygon;
mod prepared;
mod radiance;
mod render;
mod room;
mod scene;
mod screen;
mod shade;
mod spread;
mod transport;
mod truth;
pub(crate) mod vecm;
mod world;

pub use emitters::EmitterTree;
pub use error::RigError;
pub use intercept::{covered_share, InterceptedRect};
pub use prepared::PreparedRig;
pub use radiance::{flat_field, screen_radiance, DriveFrame, ScreenRadiance};
pub use render::{OwnedPoseCache, PoseCache, PoseCacheStats, RigImage, RigRenderOptions, ShadeMode};
pub use transport::GeometryTree;
pub use scene::conductor_fresnel;
pub use screen::{compute_footprints, reflectance_at, Footprint, ScreenFootprints};
pub use truth::TruthOptions;
pub use world::{
    body_behind, knee_response, BoardPlane, BoardPrint, TagGridPrint, PRINT_MEAN_SAMPLES_PER_AXIS, BoxOccluder, Flare, LightPaths, MirrorSphere, MAX_PATH_DEPTH, ProjectorConfig, RigCamera, RigObject, RigSurface, RigWorld, RoomBounce, ScreenConfig,
    ScreenPanel, ScreenReflectance, Spreading, IDENTITY_COLOUR,
};

pub mod checks;

#[cfg(test)]
mod tests;
