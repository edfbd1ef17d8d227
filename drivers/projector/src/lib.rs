//! Projector outputs over wgpu: headless (offscreen texture, read back) and the
//! fullscreen window on a monitor ([`window`], X11).
//!
//! Drive values reach the output unchanged: quantised once to round(v·255)
//! ([`quantize`]), rendered by `shaders/present.wgsl` with integer texel loads into a
//! non-sRGB `Rgba8Unorm` target ([`pipeline::OUTPUT_FORMAT`]), so a read-back is exactly
//! what was asked for.

pub mod code_cells;
pub mod compose;
pub mod config;
pub mod error;
mod gpu;
pub mod headless;
pub mod pipeline;
pub mod quantize;
mod runtime_dir;
mod target;
pub mod window;

pub use config::{AdapterChoice, HeadlessConfig};
pub use runtime_dir::ensure_runtime_dir;
pub use error::ProjectorError;
pub use headless::{HeadlessProjector, Readback};
pub use window::{MonitorChoice, MonitorInfo, WindowConfig, WindowProjector};
