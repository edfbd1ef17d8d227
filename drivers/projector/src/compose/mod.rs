//! The compositing passes on the GPU: `shaders/compose.wgsl` run as compute shaders over
//! the projector image (a pose pass keeping every level's drives, then per frame a
//! frame pass or a copy), writing packed drive values into a storage buffer. Its CPU
//! reference, and the types both take, are vilcap-illumination's `compose` module.

mod composer;
mod packing;

pub use composer::GpuComposer;
pub use packing::{pack_pixels, pack_region_words, pack_tables, TableOffsets, NO_LEVEL};
