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
//! The ψ overlay (`p`, [`overlay`]) shows the file's ψ per vertex (format version 2's
//! quality atlas) through a fixed colour map over ψ's range, dark blue at 0 to red at
//! √2, in place of the radiance. Where the file holds no ψ (a version-1 file, a writer
//! that tracks none) it falls back to the file's *sampling density* toward the current
//! view ([`shading::sampling_density`]), a proxy for ψ's ψ_h part, drawn as a red tint
//! over the radiance; the window's title (and `--screenshot`'s line) says which.

pub mod camera;
pub mod error;
pub mod gpu;
pub mod headless;
pub mod live;
pub mod overlay;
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
pub use overlay::Overlay;
pub use pipeline::ViewState;
pub use window::{run_window, WindowOptions};
