//! Illumination (image-formation.md: Driving the projector, HDR levels, Composing
//! windows): per-pixel HDR levels, the windows each camera position lights and their
//! coverage, capture plans, and the CPU reference of the compositing shader.

pub mod compose;
pub mod levels;
pub mod windows;
