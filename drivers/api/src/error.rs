//! Errors typed by cause, so a caller can tell a cut cable from a refused command.

use thiserror::Error;

pub type DeviceResult<T> = Result<T, DeviceError>;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum DeviceError {
    /// The link itself failed: port gone, permission denied, socket closed.
    #[error("{device}: transport: {message}")]
    Transport { device: String, message: String },
    /// Bytes arrived but do not parse as a reply of this protocol.
    #[error("{device}: malformed reply {reply:?}: {reason}")]
    MalformedReply { device: String, reply: String, reason: String },
    /// The device understood and refused, or reports a fault of its own.
    #[error("{device}: device reported error {code}: {message}")]
    DeviceReported { device: String, code: i64, message: String },
    /// No answer within a real-time safety bound (not part of the schedule).
    #[error("{device}: timed out after {after_secs} s waiting for {operation}")]
    Timeout { device: String, operation: String, after_secs: f64 },
    /// A request outside the declared or soft limits; refused before it reached the device.
    #[error("{device}: {quantity} = {requested} is outside [{min}, {max}]")]
    Limit { device: String, quantity: String, requested: f64, min: f64, max: f64 },
    /// The command is not valid in the device's lifecycle state.
    #[error("{device}: {operation} is not allowed while {state}")]
    WrongState { device: String, operation: String, state: String },
    /// The device cannot do this at all (a capability it lacks).
    #[error("{device}: unsupported: {what}")]
    Unsupported { device: String, what: String },
}

impl DeviceError {
    /// The device this error concerns.
    pub fn device(&self) -> &str {
        match self {
            DeviceError::Transport { device, .. }
            | DeviceError::MalformedReply { device, .. }
            | DeviceError::DeviceReported { device, .. }
            | DeviceError::Timeout { device, .. }
            | DeviceError::Limit { device, .. }
            | DeviceError::WrongState { device, .. }
            | DeviceError::Unsupported { device, .. } => device,
        }
    }

    /// A short machine-readable cause, for journals and reports.
    pub fn cause(&self) -> &'static str {
        match self {
            DeviceError::Transport { .. } => "transport",
            DeviceError::MalformedReply { .. } => "malformed-reply",
            DeviceError::DeviceReported { .. } => "device-reported",
            DeviceError::Timeout { .. } => "timeout",
            DeviceError::Limit { .. } => "limit",
            DeviceError::WrongState { .. } => "wrong-state",
            DeviceError::Unsupported { .. } => "unsupported",
        }
    }

    /// Whether the link is in doubt (a suspender's "link lost" condition).
    pub fn is_link_loss(&self) -> bool {
        matches!(self, DeviceError::Transport { .. } | DeviceError::Timeout { .. })
    }
}
