//! The one error type for bad input to the windows module: which field, and why.

/// Input the windows module cannot work with. `field` names the argument or struct
/// field (with an index where it is one of many), `reason` says what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WindowsError {
    #[error("{field}: {reason}")]
    InvalidInput { field: String, reason: String },
}

impl WindowsError {
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> WindowsError {
        WindowsError::InvalidInput { field: field.into(), reason: reason.into() }
    }
}

/// A finite, non-zero vector made unit length, or an error naming `field`.
pub(crate) fn unit_or_err(v: &nalgebra::Vector3<f64>, field: &str) -> Result<nalgebra::Vector3<f64>, WindowsError> {
    if !v.iter().all(|c| c.is_finite()) {
        return Err(WindowsError::invalid(field, format!("{v:?} is not finite")));
    }
    v.try_normalize(1e-12).ok_or_else(|| WindowsError::invalid(field, "a direction cannot be zero"))
}
