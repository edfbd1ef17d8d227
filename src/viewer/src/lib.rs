//! The SLF viewer (`vilcap view RUN`): an SLF file (docs/slf-format.md) drawn by a wgpu
//! render pipeline (shaders/slf_view.wgsl) from an orbit camera, in a winit window on
//! X11 that picks up the file while a capture rewrites it, or offscreen through the
//! same pipeline (`--screenshot`, tests, the frame-rate figure).
//!
//! Each frame shows vertex-coloured triangles with a depth buffer: every vertex's
//! radiance toward the current eye is evaluated on the CPU from the snapshot
//! (`SlfSnapshot::radiance`, only when the eye or the snapshot changed), blended across
//! each triangle by perspective-correct barycentric weights (only over the corners with
//! data, as `vilcap::slf_render` blends them), and tone-mapped in the fragment shader
//! exactly as `vilcap render`'s PNG preview is ([`tonemap`]). So the window, the
//! offscreen picture and the headless CPU render agree pixel for pixel, edges aside.
//!
//! The ψ overlay (`p`) is the file's *sampling density* toward the current view
//! ([`shading::sampling_density`]): the file holds no ψ, and the density is a proxy
//! for ψ's ψ_h part (where the SLF has few samples near the view direction). Low
//! density is drawn as a red tint over the radiance.

pub mod camera;
pub mod error;
pub mod gpu;
pub mod headless;
pub mod live;
pub mod pipeline;
pub mod shading;
pub mod synthetic;
pub mod tonemap;
pub mod window;
pub mod x11;

pub use camera::{Bounds, OrbitCamera, OrbitView};
pub use error::ViewerError;
pub use headless::Offscreen;
pub use live::{slf_folder, Loaded, Update, Watcher};
pub use pipeline::ViewState;
pub use window::{run_window, WindowOptions};
