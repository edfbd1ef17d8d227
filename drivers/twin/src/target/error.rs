//! Refusals of the target renderer, each naming the field or input at fault.

use crate::sensor::SensorError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TargetError {
    /// A parameter out of its range (`field` names it, as the struct spells it).
    #[error("target parameter `{field}` = {value}: {reason}")]
    Parameter { field: &'static str, value: f64, reason: String },
    /// The camera's intrinsics are not valid.
    #[error("camera intrinsics: {0}")]
    Intrinsics(String),
    /// The distortion cannot be inverted at a pixel corner (the lens folds over there).
    #[error("the lens distortion cannot be inverted at pixel corner ({u_px}, {v_px}): {reason}")]
    Undistort { u_px: f64, v_px: f64, reason: String },
    /// The `LensMap` was built for other intrinsics than the render is given.
    #[error("the lens map was built for other intrinsics than these")]
    LensMismatch,
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// The operating system refused a worker thread.
    #[error("cannot start a target render thread: {0}")]
    Thread(String),
}

pub(crate) fn parameter(field: &'static str, value: f64, reason: &str) -> TargetError {
    TargetError::Parameter { field, value, reason: reason.into() }
}
