use std::path::PathBuf;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum FormatError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a vilcap SLF description: {reason}")]
    NotSlf { path: PathBuf, reason: String },
    #[error("{path}: format_version {found}; this build reads {supported}")]
    Version { path: PathBuf, found: u32, supported: u32 },
    #[error("{path}: hashes to {actual}, but the description names {named}")]
    Hash { path: PathBuf, named: String, actual: String },
    #[error("{path}: {reason}")]
    Atlas { path: PathBuf, reason: String },
    #[error("{path}: field `{field}`: {reason}")]
    Field { path: PathBuf, field: String, reason: String },
    #[error("the snapshot is inconsistent: {0}")]
    Inconsistent(String),
}
