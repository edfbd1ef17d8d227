//! This driver's errors, typed by cause, and their mapping onto the kinds every
//! vilcap device shares (`vilcap_api::DeviceError`), as drivers/aravis maps its own.
//!
//! The mapping decides what the engine does: `Transport` and `Timeout` are link
//! trouble, so a pose is suspended and tried again once the link answers. A buffer the
//! kernel marks `V4L2_BUF_FLAG_ERROR`, and frames the driver dropped while it had free
//! buffers, are that kind of transient trouble (USB bandwidth, a corrupted transfer),
//! so they are `Transport` errors, never data.

use crate::convert::ConvertError;
use std::io;
use thiserror::Error;
use vilcap_api::DeviceError;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum V4lError {
    /// The driver's configuration cannot work (checked before any device is opened).
    #[error("{device}: configuration: {reason}")]
    Config { device: String, reason: String },
    /// The device node could not be opened (missing, no permission, busy).
    #[error("{device}: cannot open {path}: {message}")]
    Open { device: String, path: String, message: String },
    /// An ioctl failed because the link is gone or broken (ENODEV, EIO, ...).
    #[error("{device}: {operation}: link failed: {message}")]
    Link { device: String, operation: String, message: String },
    /// The kernel driver refused a request (EINVAL, EBUSY, EPERM, ...), or did not do
    /// what was asked (`errno` 0).
    #[error("{device}: {operation}: refused (errno {errno}): {message}")]
    Refused { device: String, operation: String, errno: i32, message: String },
    /// The node is not a single-planar streaming capture device.
    #[error("{device}: {path} is not usable: {reason}")]
    NotACaptureDevice { device: String, path: String, reason: String },
    /// The device has no such control (exposure is required; gain is optional).
    #[error("{device}: the device has no {control} control")]
    MissingControl { device: String, control: String },
    /// A vilcap pixel format this device cannot deliver, or a device without any
    /// format this driver can turn into measurement samples.
    #[error("{device}: pixel format {format} is not available (device offers: {offered})")]
    UnsupportedPixelFormat { device: String, format: String, offered: String },
    /// A setting outside what the device declares; refused before it reached the device.
    #[error("{device}: {quantity} = {requested} is outside [{min}, {max}]")]
    OutOfRange { device: String, quantity: String, requested: f64, min: f64, max: f64 },
    /// An ROI the device cannot deliver (V4L2 has no general ROI).
    #[error("{device}: ROI {width}x{height} at ({x}, {y}) is not available: {reason}")]
    RoiNotOffered { device: String, x: u32, y: u32, width: u32, height: u32, reason: String },
    /// The call is not valid in the driver's present state.
    #[error("{device}: {operation} is not allowed while {state}")]
    WrongState { device: String, operation: String, state: String },
    /// No fresh frame arrived within the caller's real-time bound.
    #[error("{device}: no frame within {after_secs} s")]
    FrameTimeout { device: String, after_secs: f64 },
    /// The kernel marked the buffer as corrupted (`V4L2_BUF_FLAG_ERROR`); its data is
    /// not returned.
    #[error("{device}: frame {sequence} was delivered with the ERROR flag; its data is discarded")]
    CorruptFrame { device: String, sequence: u64 },
    /// The device's sequence counter jumped while the driver had free buffers: frames
    /// were lost on the way.
    #[error("{device}: {missed} frame(s) lost before frame {sequence}")]
    LostFrames { device: String, sequence: u64, missed: u64 },
    /// A buffer that cannot be read as an image of the negotiated layout.
    #[error("{device}: frame {sequence} is malformed: {source}")]
    MalformedFrame { device: String, sequence: u64, source: ConvertError },
    /// A device format this driver refuses or does not know.
    #[error("{device}: {source}")]
    Format { device: String, source: ConvertError },
    /// The v4l crate panicked on what the device returned (it unwraps some fields,
    /// such as a non-UTF-8 card name or a colorspace newer than it knows).
    #[error("{device}: {operation}: the device's answer could not be decoded: {message}")]
    Undecodable { device: String, operation: String, message: String },
}

impl V4lError {
    /// A failed system call, classified by errno: link trouble or a refusal.
    pub(crate) fn from_io(device: &str, operation: &str, error: &io::Error) -> Self {
        let device = device.to_string();
        let operation = operation.to_string();
        let message = error.to_string();
        match error.raw_os_error() {
            Some(errno) if !is_link_errno(errno) => V4lError::Refused { device, operation, errno, message },
            _ => V4lError::Link { device, operation, message },
        }
    }

    pub fn device(&self) -> &str {
        match self {
            V4lError::Config { device, .. }
            | V4lError::Open { device, .. }
            | V4lError::Link { device, .. }
            | V4lError::Refused { device, .. }
            | V4lError::NotACaptureDevice { device, .. }
            | V4lError::MissingControl { device, .. }
            | V4lError::UnsupportedPixelFormat { device, .. }
            | V4lError::OutOfRange { device, .. }
            | V4lError::RoiNotOffered { device, .. }
            | V4lError::WrongState { device, .. }
            | V4lError::FrameTimeout { device, .. }
            | V4lError::CorruptFrame { device, .. }
            | V4lError::LostFrames { device, .. }
            | V4lError::MalformedFrame { device, .. }
            | V4lError::Format { device, .. }
            | V4lError::Undecodable { device, .. } => device,
        }
    }
}

/// Errnos that mean the device or its link is gone, not that a request was refused.
fn is_link_errno(errno: i32) -> bool {
    [libc::ENODEV, libc::EIO, libc::ENXIO, libc::EPIPE, libc::EBADF, libc::ESHUTDOWN, libc::ENOLINK].contains(&errno)
}

/// Run a v4l call that may panic on values it cannot decode (it `unwrap`s and
/// `expect`s some fields the kernel fills in), turning a panic into a typed error so
/// that none reaches the user. The panic hook still prints its message to stderr.
pub(crate) fn shielded<T>(device: &str, operation: &str, call: impl FnOnce() -> T) -> Result<T, V4lError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)).map_err(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic without a message".into());
        V4lError::Undecodable { device: device.into(), operation: operation.into(), message }
    })
}

/// `shielded` for calls returning `io::Result`, classifying the io error too.
pub(crate) fn ioctl<T>(device: &str, operation: &str, call: impl FnOnce() -> io::Result<T>) -> Result<T, V4lError> {
    shielded(device, operation, call)?.map_err(|e| V4lError::from_io(device, operation, &e))
}

impl From<V4lError> for DeviceError {
    fn from(e: V4lError) -> Self {
        let text = e.to_string();
        match e {
            V4lError::Open { device, .. }
            | V4lError::Link { device, .. }
            | V4lError::CorruptFrame { device, .. }
            | V4lError::LostFrames { device, .. } => DeviceError::Transport { device, message: text },
            V4lError::Refused { device, operation, errno, message } => {
                DeviceError::DeviceReported { device, code: errno as i64, message: format!("{operation}: {message}") }
            }
            V4lError::Config { device, reason } => DeviceError::Unsupported { device, what: format!("configuration: {reason}") },
            V4lError::NotACaptureDevice { device, .. }
            | V4lError::MissingControl { device, .. }
            | V4lError::UnsupportedPixelFormat { device, .. }
            | V4lError::RoiNotOffered { device, .. }
            | V4lError::Format { device, .. } => {
                let what = text.strip_prefix(&format!("{device}: ")).unwrap_or(&text).to_string();
                DeviceError::Unsupported { device, what }
            }
            V4lError::OutOfRange { device, quantity, requested, min, max } => {
                DeviceError::Limit { device, quantity, requested, min, max }
            }
            V4lError::WrongState { device, operation, state } => DeviceError::WrongState { device, operation, state },
            V4lError::FrameTimeout { device, after_secs } => {
                DeviceError::Timeout { device, operation: "a fresh frame".into(), after_secs }
            }
            V4lError::MalformedFrame { device, sequence, source } => {
                DeviceError::MalformedReply { device, reply: format!("frame {sequence}"), reason: source.to_string() }
            }
            V4lError::Undecodable { device, operation, message } => {
                DeviceError::MalformedReply { device, reply: operation, reason: message }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_maps_to_its_shared_kind_and_keeps_the_device_name() {
        let d = || "cam".to_string();
        let cases: Vec<(V4lError, &str)> = vec![
            (V4lError::Config { device: d(), reason: "no path".into() }, "unsupported"),
            (V4lError::Open { device: d(), path: "/dev/video9".into(), message: "gone".into() }, "transport"),
            (V4lError::Link { device: d(), operation: "DQBUF".into(), message: "EIO".into() }, "transport"),
            (V4lError::Refused { device: d(), operation: "S_FMT".into(), errno: 22, message: "x".into() }, "device-reported"),
            (V4lError::NotACaptureDevice { device: d(), path: "/dev/video1".into(), reason: "metadata node".into() }, "unsupported"),
            (V4lError::MissingControl { device: d(), control: "exposure".into() }, "unsupported"),
            (V4lError::UnsupportedPixelFormat { device: d(), format: "rgb16".into(), offered: "GREY".into() }, "unsupported"),
            (V4lError::OutOfRange { device: d(), quantity: "q".into(), requested: 2.0, min: 0.0, max: 1.0 }, "limit"),
            (V4lError::RoiNotOffered { device: d(), x: 1, y: 0, width: 2, height: 2, reason: "r".into() }, "unsupported"),
            (V4lError::WrongState { device: d(), operation: "grab".into(), state: "not streaming".into() }, "wrong-state"),
            (V4lError::FrameTimeout { device: d(), after_secs: 1.0 }, "timeout"),
            (V4lError::CorruptFrame { device: d(), sequence: 3 }, "transport"),
            (V4lError::LostFrames { device: d(), sequence: 9, missed: 2 }, "transport"),
            (
                V4lError::MalformedFrame { device: d(), sequence: 1, source: ConvertError::ShortBuffer { needed: 4, got: 3 } },
                "malformed-reply",
            ),
            (
                V4lError::Format { device: d(), source: ConvertError::Unknown { fourcc: "ABCD".into() } },
                "unsupported",
            ),
            (V4lError::Undecodable { device: d(), operation: "QUERYCAP".into(), message: "utf8".into() }, "malformed-reply"),
        ];
        for (e, cause) in cases {
            let mapped: DeviceError = e.clone().into();
            assert_eq!(mapped.cause(), cause, "{e}");
            assert_eq!(mapped.device(), "cam", "{e}");
            assert_eq!(e.device(), "cam");
        }
    }

    #[test]
    fn lost_and_corrupt_frames_are_link_trouble_so_the_engine_retries() {
        let e: DeviceError = V4lError::CorruptFrame { device: "cam".into(), sequence: 7 }.into();
        assert!(e.is_link_loss());
        assert!(e.to_string().contains("frame 7"), "{e}");
    }

    #[test]
    fn io_errors_are_classified_by_errno() {
        let gone = io::Error::from_raw_os_error(libc::ENODEV);
        assert!(matches!(V4lError::from_io("cam", "DQBUF", &gone), V4lError::Link { .. }));
        let invalid = io::Error::from_raw_os_error(libc::EINVAL);
        assert!(matches!(V4lError::from_io("cam", "S_FMT", &invalid), V4lError::Refused { errno, .. } if errno == libc::EINVAL));
        let no_errno = io::Error::new(io::ErrorKind::TimedOut, "poll");
        assert!(matches!(V4lError::from_io("cam", "poll", &no_errno), V4lError::Link { .. }));
    }

    #[test]
    fn a_panic_inside_the_v4l_crate_becomes_a_typed_error() {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let r: Result<(), V4lError> = shielded("cam", "QUERYCAP", || panic!("invalid utf-8"));
        std::panic::set_hook(prev);
        match r {
            Err(V4lError::Undecodable { message, operation, .. }) => {
                assert_eq!(operation, "QUERYCAP");
                assert!(message.contains("invalid utf-8"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }
}
