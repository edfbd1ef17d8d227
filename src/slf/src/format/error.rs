use std::path::PathBuf;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum FormatError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a vilcap SLF description: {reason}")]
    NotSlf { path: PathBuf, reason: String },
    #[error("{path}: format_version {found}; this build reads {oldest} to {newest}")]
    Version { path: PathBuf, found: u32, oldest: u32, newest: u32 },
    /// `path` the atlas, `field` the description's field naming it.
    #[error("{path} (field `{field}`): hashes to {actual}, but the description names {named}")]
    Hash { path: PathBuf, field: String, named: String, actual: String },
    #[error("{path} (field `{field}`): {reason}")]
    Atlas { path: PathBuf, field: String, reason: String },
    #[error("{path}: field `{field}`: {reason}")]
    Field { path: PathBuf, field: String, reason: String },
    #[error("the snapshot is inconsistent: {0}")]
    Inconsistent(String),
}
