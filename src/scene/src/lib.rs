//! What the digital twin and the core share: the rig file schema and its checks, content
//! hashes, and the one way input files report their faults (file, line, column, field).
//! Calibration types, meshes, materials and probes join this crate with the twin.

pub mod hash;
pub mod input_error;
pub mod rig;
pub mod sync;

pub use hash::{sha256_hex, ContentHash};
pub use input_error::{InputError, InputErrorKind, Location};
pub use rig::{CameraSpec, LoadedRig, PanTiltSpec, ProjectorSpec, RigFile, SimulationSpec};

pub mod calibration;
pub mod material;
pub mod mesh;
pub mod probe;
pub mod world;
pub mod export;
