//! The SLF file format (docs/slf-format.md): a folder with `slf.json`, which describes
//! the SLF and names its EXR atlases by path and sha256, and the atlases themselves.
//! Written as the SLF is built (a snapshot after each pose), read back bit for bit.
//!
//! - `snapshot.rs`: the SLF as the file holds it, and its evaluation.
//! - `atlas.rs`: per-element channels as EXR texels.
//! - `files.rs`: writing and reading the folder.

mod atlas;
mod error;
mod files;
mod snapshot;

#[cfg(test)]
mod tests;

pub use atlas::ATLAS_WIDTH;
pub use error::FormatError;
pub use files::{read_snapshot, write_snapshot, DESCRIPTION_FILE, FORMAT_NAME, FORMAT_VERSION};
pub use snapshot::{ModelSnapshot, PartSnapshot, SlfSnapshot, SnapshotGeometry, SvdSnapshot, WlsSnapshot};
