//! Errors of the rig renderer: bad input is reported with the field and the reason,
//! never a panic.

use crate::geometry::GeometryError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// A world or option parameter that makes no sense (named, with its value).
    #[error("rig parameter {field} = {value}: {reason}")]
    InvalidParameter { field: String, value: String, reason: String },
    /// A light path whose switch is on but which the twin does not model yet.
    #[error("light path `{0}` is not modelled yet (path depth 1 only); switch it off")]
    NotModelled(&'static str),
    /// A frame or image whose size is not the projector's.
    #[error("{what} is {got_w} × {got_h} px; the projector is {want_w} × {want_h}")]
    Size { what: &'static str, got_w: u32, got_h: u32, want_w: u32, want_h: u32 },
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// Writing the true calibration failed its own validation.
    #[error("true calibration does not validate: {0}")]
    Calibration(String),
}

pub(crate) fn invalid(field: impl Into<String>, value: impl std::fmt::Debug, reason: impl Into<String>) -> RigError {
    RigError::InvalidParameter { field: field.into(), value: format!("{value:?}"), reason: reason.into() }
}
