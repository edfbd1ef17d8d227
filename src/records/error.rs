//! The one error type of the records module. Every variant names the file it is
//! about, because a run folder holds many files and "permission denied" alone
//! does not tell an operator which one to look at.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RecordsError {
    #[error("cannot {op} {path}: {source}")]
    Io {
        path: PathBuf,
        op: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is corrupt at line {line}: {reason}")]
    Corrupt {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    #[error("{path} already exists; run records are never overwritten")]
    Exists { path: PathBuf },
    #[error("{path} is not a run folder: {reason}")]
    NotARun { path: PathBuf, reason: String },
    #[error("EXR file {path}: {reason}")]
    Exr { path: PathBuf, reason: String },
    #[error("JSON file {path}: {reason}")]
    Json { path: PathBuf, reason: String },
    #[error("invalid run name {name:?}: {reason}")]
    InvalidName { name: String, reason: String },
}

pub type RecordsResult<T> = Result<T, RecordsError>;

impl RecordsError {
    /// Shorthand for the common case: wrap an I/O error with its path and operation.
    pub fn io(path: impl Into<PathBuf>, op: &'static str, source: std::io::Error) -> Self {
        RecordsError::Io {
            path: path.into(),
            op,
            source,
        }
    }
}

/// Attach a path and an operation to an `io::Result`.
pub(crate) trait IoContext<T> {
    fn ctx(self, path: &std::path::Path, op: &'static str) -> RecordsResult<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn ctx(self, path: &std::path::Path, op: &'static str) -> RecordsResult<T> {
        self.map_err(|source| RecordsError::io(path, op, source))
    }
}
