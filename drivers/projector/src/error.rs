//! What can go wrong on the way to the projector's output, by cause, and how each cause
//! maps onto the shared [`DeviceError`] that the engine understands.

use thiserror::Error;
use vilcap_api::DeviceError;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum ProjectorError {
    /// No adapter matched the request: nothing to render with on this machine.
    #[error("no GPU adapter ({wanted}); adapters seen: [{seen}]")]
    NoAdapter { wanted: String, seen: String },
    /// The adapter exists but would not give us a device.
    #[error("could not open a device on adapter {adapter:?}: {message}")]
    RequestDevice { adapter: String, message: String },
    /// The projector's own size does not fit the device (or is zero).
    #[error("{quantity} = {requested} is outside [{min}, {max}]")]
    Size { quantity: String, requested: f64, min: f64, max: f64 },
    /// A command that needs a lifecycle state the projector is not in.
    #[error("{operation} is not allowed while {state}")]
    WrongState { operation: String, state: String },
    /// A frame or texture whose shape does not match the output.
    #[error("{0}")]
    BadSource(String),
    /// wgpu reported a validation or out-of-memory error for our own commands.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The GPU did not finish within the real-time safety bound.
    #[error("GPU work did not finish within {after_secs} s")]
    Timeout { after_secs: f64 },
    /// The device was lost, or the read-back buffer could not be mapped.
    #[error("GPU link: {0}")]
    Link(String),
    /// The X display (winit's event loop) could not be opened or has gone away.
    #[error("X display: {0}")]
    Display(String),
    /// The configured monitor does not exist; names every monitor that does.
    #[error("no monitor {wanted} (field `monitor`); monitors: [{seen}]")]
    NoMonitor { wanted: String, seen: String },
    /// The window surface offers no linear 8-bit format: an sRGB one would re-encode
    /// drive values on scan-out, so it is refused rather than used.
    #[error("the window surface offers no Bgra8Unorm or Rgba8Unorm format (only {offered}); an sRGB format would re-encode drive values")]
    SurfaceFormat { offered: String },
    /// Creating, configuring or acquiring from the window or its surface failed.
    #[error("window {operation}: {message}")]
    Window { operation: String, message: String },
}

impl ProjectorError {
    /// Name the device and pick the shared cause. No adapter is `Unsupported` (it will
    /// not come back by waiting), a lost device is `Transport` (a suspender may retry).
    pub fn into_device_error(self, device: &str) -> DeviceError {
        let device = device.to_string();
        match self {
            e @ ProjectorError::NoAdapter { .. } => DeviceError::Unsupported { device, what: e.to_string() },
            e @ (ProjectorError::NoMonitor { .. } | ProjectorError::SurfaceFormat { .. }) => {
                DeviceError::Unsupported { device, what: e.to_string() }
            }
            e @ (ProjectorError::RequestDevice { .. }
            | ProjectorError::Link(_)
            | ProjectorError::Display(_)
            | ProjectorError::Window { .. }) => {
                DeviceError::Transport { device, message: e.to_string() }
            }
            ProjectorError::Size { quantity, requested, min, max } => DeviceError::Limit { device, quantity, requested, min, max },
            ProjectorError::WrongState { operation, state } => DeviceError::WrongState { device, operation, state },
            ProjectorError::BadSource(what) => DeviceError::Unsupported { device, what },
            ProjectorError::Gpu(message) => DeviceError::DeviceReported { device, code: GPU_ERROR_CODE, message },
            ProjectorError::Timeout { after_secs } => {
                DeviceError::Timeout { device, operation: "GPU render and read-back".into(), after_secs }
            }
        }
    }
}

/// The `code` of a [`DeviceError::DeviceReported`] that came from wgpu's own checks
/// (wgpu has no numeric codes; one fixed value lets journals group them).
pub const GPU_ERROR_CODE: i64 = 1;
