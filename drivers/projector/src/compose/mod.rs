//! The compositing pass on the GPU: `shaders/compose.wgsl` run as a compute shader over
//! the projector image, writing drive values into an `Rgba8Unorm` storage texture. Its
//! CPU reference, and the types both take, are vilcap-illumination's `compose` module.

mod composer;
mod packing;

pub use composer::GpuComposer;
pub use packing::{pack_pixels, pack_region_words, pack_tables, TableOffsets, NO_LEVEL};
