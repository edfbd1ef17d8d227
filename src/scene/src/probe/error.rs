//! The one error type of the probe module. Every variant that comes from a file names
//! it, so a user sees which probe and why without a backtrace.

use std::path::PathBuf;

use super::texel_check::TexelReport;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProbeError {
    /// The texel buffer does not fit the stated size, or the size is not 2:1.
    #[error("probe of {width}x{height}: {reason}")]
    Shape {
        width: usize,
        height: usize,
        reason: String,
    },
    /// NaN, infinite or negative texels, refused rather than passed on.
    #[error("{source_name}: {report}")]
    BadTexels {
        source_name: String,
        // Boxed: the report is large and errors travel by value through every `?`.
        report: Box<TexelReport>,
    },
    /// A parameter of an analytic probe or a rotation that makes no sense.
    #[error("invalid probe parameter: {0}")]
    InvalidParameter(String),
    /// Reading or writing an EXR file failed (I/O, decoding, channels, shape).
    #[error("{}: {reason}", path.display())]
    Exr { path: PathBuf, reason: String },
}

pub type ProbeResult<T> = Result<T, ProbeError>;
