//! The SLF file format (docs/slf-format.md): a folder with `slf.json`, which describes
//! the SLF and names its EXR atlases by path and sha256, and the atlases themselves.
//! Written as the SLF is built (a snapshot after each pose), read back bit for bit.
//!
//! - `snapshot.rs`: the SLF as the file holds it, and its evaluation.
//! - `atlas.rs`: per-element channels as EXR texels.
//! - `quality.rs`: the optional per-vertex quality atlas (ψ, ψ_p, ψ_h; version 2) and
//!   ψ_h per hemisphere direction (version 3).
//! - `files.rs`: writing and reading the folder.

mod atlas;
mod error;
mod files;
mod quality;
mod snapshot;

#[cfg(test)]
mod tests;

pub use atlas::ATLAS_WIDTH;
pub use error::FormatError;
pub use files::{read_snapshot, read_snapshot_with_quality, write_snapshot, write_snapshot_with_quality, DESCRIPTION_FILE, FORMAT_NAME, FORMAT_VERSION, OLDEST_FORMAT_VERSION};
pub use quality::{DirectionalPsiH, VertexQuality, PSI_MAX};
pub use snapshot::{ModelSnapshot, PartSnapshot, SlfSnapshot, SnapshotGeometry, SvdSnapshot, WlsCellsSnapshot, WlsSnapshot};
