//! Errors of probe files other than the lat-long EXR path of exr_io.rs: Radiance HDR,
//! PFM, any-shape EXR, layouts and the one loader. Every variant names the file, so a
//! user sees which probe and why. Errors of the probe itself (shape, bad parameters,
//! EXR decoding) stay [`ProbeError`] and pass through unchanged, since they name the
//! file already where one is involved.

use std::fmt;
use std::path::PathBuf;

use super::error::ProbeError;
use super::layout::ProbeLayout;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProbeFileError {
    /// The file could not be read or written at all.
    #[error("{}: {reason}", path.display())]
    Io { path: PathBuf, reason: String },
    /// A PFM file whose header or data is malformed.
    #[error("{}: not a valid PFM file: {problem}", path.display())]
    Pfm { path: PathBuf, problem: PfmProblem },
    /// A Radiance HDR (RGBE) file the `image` crate's codec refused, or values it cannot hold.
    #[error("{}: Radiance HDR: {reason}", path.display())]
    RadianceHdr { path: PathBuf, reason: String },
    /// The extension names no probe format this module reads.
    #[error("{}: {reason}", path.display())]
    UnknownFormat { path: PathBuf, reason: String },
    /// The image's shape does not fit the layout asked for, or no layout fits it.
    #[error("{}: {reason}", path.display())]
    Layout { path: PathBuf, layout: Option<ProbeLayout>, reason: String },
    /// The probe (or the EXR codec) refused; the message names the file where one is read.
    #[error(transparent)]
    Probe(#[from] ProbeError),
}

/// What is wrong with a PFM file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PfmProblem {
    /// The first two bytes are not `PF` (colour) or `Pf` (grey).
    BadMagic { found: String },
    /// The header ended before `field` (width, height or scale) was complete.
    HeaderEnded { field: &'static str },
    /// `field` is not what PFM allows there (`found` is the text read, cut short).
    BadField { field: &'static str, found: String, reason: &'static str },
    /// Fewer pixel bytes than width × height × channels × 4.
    Truncated { expected_bytes: usize, found_bytes: usize },
    /// More bytes than the header's size accounts for: the header lies about the size.
    TrailingBytes { expected_bytes: usize, found_bytes: usize },
}

impl fmt::Display for PfmProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PfmProblem::BadMagic { found } => {
                write!(f, "starts with {found:?}, not \"PF\" (colour) or \"Pf\" (grey)")
            }
            PfmProblem::HeaderEnded { field } => write!(f, "the header ends before the {field}"),
            PfmProblem::BadField { field, found, reason } => {
                write!(f, "{field} {found:?}: {reason}")
            }
            PfmProblem::Truncated { expected_bytes, found_bytes } => write!(
                f,
                "truncated: the header promises {expected_bytes} bytes of pixels, \
                 the file has {found_bytes}"
            ),
            PfmProblem::TrailingBytes { expected_bytes, found_bytes } => write!(
                f,
                "{} bytes after the {expected_bytes} bytes of pixels the header promises \
                 (wrong size in the header?)",
                found_bytes - expected_bytes
            ),
        }
    }
}

pub type ProbeFileResult<T> = Result<T, ProbeFileError>;
