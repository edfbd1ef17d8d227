//! The one error type for loading still files: every variant names the file, and where a
//! field of the file is at fault, the field and the reason, so that a refusal can be acted
//! on without opening a hex editor.

use std::path::PathBuf;
use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum StillError {
    /// The file (or folder) could not be read at all.
    #[error("{}: cannot read: {message}", path.display())]
    Io { path: PathBuf, message: String },

    /// A non-linear format where the use needs values proportional to exposure.
    #[error("{}: {format} refused: {reason}", path.display())]
    NonLinear { path: PathBuf, format: &'static str, reason: String },

    /// The EXIF a sequence needs is absent and the caller stated no substitute.
    #[error("{}: EXIF {field} is missing: {why}", path.display())]
    MissingExif { path: PathBuf, field: &'static str, why: String },

    /// An EXIF field is present but unusable (zero exposure, a date that is not one).
    #[error("{}: EXIF {field} = {value}: {reason}", path.display())]
    InvalidExif { path: PathBuf, field: &'static str, value: String, reason: String },

    /// The file is cut short: a directory, a strip or a JPEG segment runs past its end.
    /// From a watched folder this is returned only once the timeout has passed with the
    /// file still incomplete (`waited_secs` says how long); an import reports it at once.
    #[error("{}: incomplete ({reason}){}", path.display(), waited_suffix(*waited_secs))]
    Incomplete { path: PathBuf, reason: String, waited_secs: Option<f64> },

    /// The bytes are there but do not decode (a damaged file, not a short one).
    #[error("{}: {field} does not decode: {reason}", path.display())]
    Undecodable { path: PathBuf, field: String, reason: String },

    /// A well-formed file of a kind this crate does not turn into frames.
    #[error("{}: {field} unsupported: {reason}", path.display())]
    Unsupported { path: PathBuf, field: String, reason: String },

    /// No new file arrived in a watched folder within the timeout.
    #[error("{}: no new file arrived within {waited_secs} s", dir.display())]
    Timeout { dir: PathBuf, waited_secs: f64 },
}

fn waited_suffix(waited_secs: Option<f64>) -> String {
    match waited_secs {
        Some(s) => format!(", still so after waiting {s:.3} s"),
        None => String::new(),
    }
}

impl StillError {
    /// The file (or, for a timeout, the folder) the error concerns.
    pub fn path(&self) -> &std::path::Path {
        match self {
            StillError::Io { path, .. }
            | StillError::NonLinear { path, .. }
            | StillError::MissingExif { path, .. }
            | StillError::InvalidExif { path, .. }
            | StillError::Incomplete { path, .. }
            | StillError::Undecodable { path, .. }
            | StillError::Unsupported { path, .. } => path,
            StillError::Timeout { dir, .. } => dir,
        }
    }

    /// Whether a file still being written could explain this error, so that a watcher
    /// should look again later rather than give up on the file. A refusal of what the
    /// file *is* (JPEG, missing EXIF, an unsupported layout) is final.
    pub fn may_be_incomplete(&self) -> bool {
        matches!(self, StillError::Incomplete { .. } | StillError::Undecodable { .. } | StillError::Io { .. })
    }

    /// A short machine-readable cause, for journals and tests.
    pub fn cause(&self) -> &'static str {
        match self {
            StillError::Io { .. } => "io",
            StillError::NonLinear { .. } => "non-linear",
            StillError::MissingExif { .. } => "missing-exif",
            StillError::InvalidExif { .. } => "invalid-exif",
            StillError::Incomplete { .. } => "incomplete",
            StillError::Undecodable { .. } => "undecodable",
            StillError::Unsupported { .. } => "unsupported",
            StillError::Timeout { .. } => "timeout",
        }
    }
}
