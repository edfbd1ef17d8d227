//! Errors of the ground-truth renders: bad options and what the other modules report.

use vilcap_scene::probe::ProbeError;

use crate::geometry::GeometryError;

#[derive(Debug, thiserror::Error)]
pub enum GroundTruthError {
    #[error("render option {name} = {value}: {reason}")]
    InvalidOption { name: &'static str, value: String, reason: String },
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    #[error(transparent)]
    Probe(#[from] ProbeError),
    #[error("material: {0}")]
    Material(#[from] vilcap_scene::material::MaterialError),
    #[error("{context}: {source}")]
    Io { context: String, source: std::io::Error },
}
