//! The crate's one error type. Every fallible public function returns it, so callers
//! match on a variant instead of parsing a message.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum AprilTagError {
    /// `pixels.len()` disagrees with `width * height` (one byte per pixel, no padding).
    #[error("image data has {actual} bytes, but {width}x{height} needs {expected}")]
    ImageSize {
        width: u32,
        height: u32,
        expected: usize,
        actual: usize,
    },
    /// libapriltag indexes with C `int`; larger images would overflow inside it.
    #[error("image {width}x{height} is too large for libapriltag")]
    ImageTooLarge { width: u32, height: u32 },
    #[error("invalid detector setting {field}: {reason}")]
    InvalidConfig {
        field: &'static str,
        reason: &'static str,
    },
    /// A C allocation returned NULL.
    #[error("libapriltag could not allocate {what}")]
    Alloc { what: &'static str },
    /// The library handed back something the wrapper cannot trust (e.g. a zarray whose
    /// element size is not a pointer's). Treated as a bug, reported instead of read.
    #[error("libapriltag returned malformed data: {what}")]
    Malformed { what: &'static str },
    #[error("tag id {id} is not in {family} (it has {ncodes} codes)")]
    UnknownTagId {
        id: u32,
        family: &'static str,
        ncodes: u32,
    },
    #[error("invalid board: {reason}")]
    InvalidBoard { reason: String },
    #[error("invalid render settings: {reason}")]
    InvalidRender { reason: String },
    #[error("board TOML: {0}")]
    BoardToml(#[from] toml::de::Error),
    #[error("board TOML (writing): {0}")]
    BoardTomlWrite(#[from] toml::ser::Error),
    #[error("board JSON: {0}")]
    BoardJson(#[from] serde_json::Error),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A board file whose extension is neither `.toml` nor `.json`.
    #[error("{path}: board files must end in .toml or .json")]
    UnknownBoardFormat { path: PathBuf },
    /// The camera's calibration fails its own checks (`CameraIntrinsics::validate`).
    #[error("camera intrinsics: {reason}")]
    InvalidIntrinsics { reason: String },
    #[error("invalid pose setting {field}: {reason}")]
    InvalidPoseConfig {
        field: &'static str,
        reason: &'static str,
    },
    /// A frame the tracker cannot read: its samples disagree with its size, or its size
    /// with the camera's calibration.
    /// The twin could not render a board image (feature `twin`).
    #[error("twin board image: {reason}")]
    TwinRender { reason: String },
    #[error("frame: {reason}")]
    InvalidFrame { reason: String },
    /// OpenCV refused or failed (`operation` is the OpenCV function).
    #[error("OpenCV {operation}: {message}")]
    OpenCv {
        operation: &'static str,
        message: String,
    },
}

impl AprilTagError {
    /// Wraps an OpenCV error with the name of the call that raised it.
    pub(crate) fn opencv(operation: &'static str) -> impl FnOnce(opencv::Error) -> AprilTagError {
        move |e| AprilTagError::OpenCv {
            operation,
            message: e.to_string(),
        }
    }
}
