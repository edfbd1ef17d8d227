//! Why an export failed; every variant names the file or the input at fault.

use crate::mesh::MeshError;
use crate::probe::ProbeError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    #[error(transparent)]
    Probe(#[from] ProbeError),
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The input cannot be exported as given (no poses, a frame for a plane the screen
    /// lacks, an image of the wrong size).
    #[error("scene export: {0}")]
    Invalid(String),
    #[error("{path}: scene.json: {reason}")]
    Json { path: String, reason: String },
}
