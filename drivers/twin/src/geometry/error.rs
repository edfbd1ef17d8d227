//! Errors of the geometry module: bad input is reported, never a panic.

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A ray needs a finite origin and a non-zero, finite direction.
    #[error("invalid ray: origin {origin_m:?}, direction {dir:?}")]
    InvalidRay { origin_m: [f64; 3], dir: [f64; 3] },
    /// The mesh cannot be traced: an index out of range, a non-finite position, or
    /// attribute arrays of the wrong length.
    #[error("mesh cannot be traced: {0}")]
    InvalidMesh(String),
    /// A camera parameter that makes no sense (named, with its value).
    #[error("camera parameter {name} = {value}: {reason}")]
    InvalidCamera { name: &'static str, value: String, reason: String },
}
