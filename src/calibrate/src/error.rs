//! What a calibration refuses, naming the input (or field) and why, so a caller can say
//! which capture to redo rather than that "calibration failed".

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum CalibrateError {
    /// An input is malformed: `input` names it (a field, a view, a level), `reason` says how.
    #[error("{input}: {reason}")]
    InvalidInput { input: String, reason: String },
    /// Fewer usable views than a fit of this model needs.
    #[error("{found} usable views, at least {need} needed (the focal length, principal point and distortion need views at varied tilts)")]
    TooFewViews { found: usize, need: usize },
    /// A view with too few of the board's corners to give it a pose.
    #[error("view {view}: {found} usable corners, at least {need} needed")]
    TooFewCorners { view: usize, found: usize, need: usize },
    /// Fewer photon-transfer levels in the linear range than a line fit needs.
    #[error("{found} levels in the linear range (dark included), at least {need} needed")]
    TooFewLevels { found: usize, need: usize },
    /// Fewer samples of some kind (ramp drives, reference colours) than the fit needs.
    #[error("{input}: {found} samples, at least {need} needed")]
    TooFewSamples { input: String, found: usize, need: usize },
    /// The data do not give a meaningful answer (a negative gain, a fit that did not converge).
    #[error("{quantity}: {reason}")]
    Unphysical { quantity: &'static str, reason: String },
    /// OpenCV refused or failed; `operation` is the OpenCV function.
    #[error("OpenCV {operation}: {message}")]
    OpenCv { operation: &'static str, message: String },
    /// Fewer tracked poses than the pan/tilt kinematics fit needs.
    #[error("{found} usable poses, at least {need} needed (the kinematics need both axes moved over several angles)")]
    TooFewPoses { found: usize, need: usize },
    /// The poses do not determine the model: an axis that did not move (enough), or
    /// motion that leaves some parameter free. `reason` says which.
    #[error("degenerate motion: {reason}")]
    DegenerateMotion { reason: String },
    /// An iterative fit stopped at its iteration limit before it converged.
    #[error("{quantity}: no convergence after {iterations} iterations ({reason})")]
    NotConverged { quantity: &'static str, iterations: usize, reason: String },
    /// The measured geometry does not determine the answer (points on a line, a plane
    /// seen edge-on, two screen planes too near parallel to give a fold).
    #[error("degenerate geometry: {reason}")]
    DegenerateGeometry { reason: String },
}

impl CalibrateError {
    pub(crate) fn invalid(input: impl Into<String>, reason: impl Into<String>) -> CalibrateError {
        CalibrateError::InvalidInput { input: input.into(), reason: reason.into() }
    }

    pub(crate) fn opencv(operation: &'static str) -> impl FnOnce(opencv::Error) -> CalibrateError {
        move |e| CalibrateError::OpenCv { operation, message: e.to_string() }
    }
}
