//! Scene export: a folder from which an independent renderer (Mitsuba, Blender, a
//! path tracer of one's own) can rebuild what the twin renders: `scene.json` (format.rs;
//! documented in docs/scene-export.md), the object's mesh as OBJ, the probe as EXR and
//! the screen's radiance per frame as EXR, each named in the JSON with its sha256.

mod error;
mod exr_rgb;
pub mod format;
mod matrices;
mod write;

#[cfg(test)]
mod tests;

pub use error::ExportError;
pub use exr_rgb::write_rgb_exr;
pub use format::*;
pub use write::{export_scene, read_scene_json, SceneInput, ScreenFrame};
