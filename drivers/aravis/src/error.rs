//! This driver's errors, typed by cause, and their mapping onto the kinds every
//! vilcap device shares (`vilcap_api::DeviceError`), as drivers/sim maps its faults.
//!
//! The mapping decides what the engine does: `Transport` and `Timeout` are link
//! trouble, so a pose is suspended and tried again once the link answers; a lost UDP
//! packet is exactly that kind of transient trouble (GigE Vision has no reliable
//! delivery, and a camera that does not resend loses the frame), so an incomplete
//! frame is a `Transport` error, never data.

use aravis::glib;
use thiserror::Error;
use vilcap_api::DeviceError;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum AravisError {
    /// The camera could not be opened (not found, or it did not answer).
    #[error("{device}: cannot open camera {target:?}: {message}")]
    Open { device: String, target: String, message: String },
    /// A control-channel (GVCP / USB3 control) request failed on the link.
    #[error("{device}: {operation}: link failed: {message}")]
    Link { device: String, operation: String, message: String },
    /// The device (or its GenICam description) refused a request.
    #[error("{device}: {operation}: refused ({code}): {message}")]
    Refused { device: String, operation: String, code: i64, message: String },
    /// The device has no such feature (or not this value of it).
    #[error("{device}: unsupported: {what}")]
    Missing { device: String, what: String },
    /// A vilcap pixel format this device cannot deliver, or a device format this
    /// driver cannot turn into samples.
    #[error("{device}: pixel format {format} is not supported (device offers: {offered})")]
    UnsupportedPixelFormat { device: String, format: String, offered: String },
    /// A setting outside what the device declares; refused before it reached the device.
    #[error("{device}: {quantity} = {requested} is outside [{min}, {max}]")]
    OutOfRange { device: String, quantity: String, requested: f64, min: f64, max: f64 },
    /// The call is not valid in the driver's present state (not connected, not
    /// streaming, or streaming when the payload must not change).
    #[error("{device}: {operation} is not allowed while {state}")]
    WrongState { device: String, operation: String, state: String },
    /// No frame arrived within the caller's real-time bound.
    #[error("{device}: no frame within {after_secs} s of the trigger")]
    FrameTimeout { device: String, after_secs: f64 },
    /// A frame arrived with packets missing (lost and not resent), or was closed
    /// before it was whole; its data is not returned.
    #[error("{device}: frame {frame_id} incomplete ({status}); its data is discarded")]
    IncompleteFrame { device: String, frame_id: u64, status: String },
    /// A complete frame that cannot be read as an image of its declared layout.
    #[error("{device}: frame {frame_id} is malformed: {reason}")]
    MalformedFrame { device: String, frame_id: u64, reason: String },
}

impl AravisError {
    /// A failed Aravis call, classified by its GError domain and code.
    pub(crate) fn from_glib(device: &str, operation: &str, error: &glib::Error) -> Self {
        let device = device.to_string();
        let operation = operation.to_string();
        let message = error.message().to_string();
        if let Some(kind) = error.kind::<aravis::DeviceError>() {
            use aravis::DeviceError as D;
            return match kind {
                D::Timeout | D::NotConnected | D::TransferError | D::ProtocolError => {
                    AravisError::Link { device, operation, message }
                }
                D::FeatureNotFound | D::WrongFeature => {
                    AravisError::Missing { device, what: format!("{operation}: {message}") }
                }
                D::NotFound => AravisError::Open { device, target: operation, message },
                other => AravisError::Refused { device, operation, code: glib_code(other), message },
            };
        }
        if let Some(kind) = error.kind::<aravis::GcError>() {
            use aravis::GcError as G;
            return match kind {
                G::NodeNotFound | G::PropertyNotDefined | G::EnumEntryNotFound | G::PvalueNotDefined => {
                    AravisError::Missing { device, what: format!("{operation}: {message}") }
                }
                other => AravisError::Refused { device, operation, code: glib_code(other), message },
            };
        }
        AravisError::Refused { device, operation, code: -1, message }
    }

    pub fn device(&self) -> &str {
        match self {
            AravisError::Open { device, .. }
            | AravisError::Link { device, .. }
            | AravisError::Refused { device, .. }
            | AravisError::Missing { device, .. }
            | AravisError::UnsupportedPixelFormat { device, .. }
            | AravisError::OutOfRange { device, .. }
            | AravisError::WrongState { device, .. }
            | AravisError::FrameTimeout { device, .. }
            | AravisError::IncompleteFrame { device, .. }
            | AravisError::MalformedFrame { device, .. } => device,
        }
    }
}

fn glib_code<T: glib::translate::IntoGlib<GlibType = i32>>(kind: T) -> i64 {
    kind.into_glib() as i64
}

impl From<AravisError> for DeviceError {
    fn from(e: AravisError) -> Self {
        let text = e.to_string();
        match e {
            AravisError::Open { device, .. }
            | AravisError::Link { device, .. }
            | AravisError::IncompleteFrame { device, .. } => DeviceError::Transport { device, message: text },
            AravisError::Refused { device, code, message, operation } => {
                DeviceError::DeviceReported { device, code, message: format!("{operation}: {message}") }
            }
            AravisError::Missing { device, what } => DeviceError::Unsupported { device, what },
            AravisError::UnsupportedPixelFormat { device, format, offered } => {
                DeviceError::Unsupported { device, what: format!("pixel format {format} (device offers: {offered})") }
            }
            AravisError::OutOfRange { device, quantity, requested, min, max } => {
                DeviceError::Limit { device, quantity, requested, min, max }
            }
            AravisError::WrongState { device, operation, state } => {
                DeviceError::WrongState { device, operation, state }
            }
            AravisError::FrameTimeout { device, after_secs } => {
                DeviceError::Timeout { device, operation: "frame after software trigger".into(), after_secs }
            }
            AravisError::MalformedFrame { device, frame_id, reason } => {
                DeviceError::MalformedReply { device, reply: format!("frame {frame_id}"), reason }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_incomplete_frame_is_link_trouble_so_the_engine_retries_the_pose() {
        let e: DeviceError =
            AravisError::IncompleteFrame { device: "cam".into(), frame_id: 7, status: "MissingPackets".into() }.into();
        assert_eq!(e.cause(), "transport");
        assert!(e.is_link_loss());
        assert!(e.to_string().contains("frame 7 incomplete"), "{e}");
    }

    #[test]
    fn each_cause_maps_to_its_shared_kind() {
        let d = || "cam".to_string();
        let cases: Vec<(AravisError, &str)> = vec![
            (AravisError::FrameTimeout { device: d(), after_secs: 1.0 }, "timeout"),
            (
                AravisError::OutOfRange { device: d(), quantity: "q".into(), requested: 2.0, min: 0.0, max: 1.0 },
                "limit",
            ),
            (
                AravisError::UnsupportedPixelFormat { device: d(), format: "rgb16".into(), offered: "mono8".into() },
                "unsupported",
            ),
            (
                AravisError::WrongState { device: d(), operation: "grab".into(), state: "not streaming".into() },
                "wrong-state",
            ),
            (AravisError::MalformedFrame { device: d(), frame_id: 1, reason: "short".into() }, "malformed-reply"),
            (
                AravisError::Refused { device: d(), operation: "w".into(), code: 3, message: "no".into() },
                "device-reported",
            ),
            (AravisError::Link { device: d(), operation: "r".into(), message: "gone".into() }, "transport"),
        ];
        for (e, cause) in cases {
            let mapped: DeviceError = e.clone().into();
            assert_eq!(mapped.cause(), cause, "{e}");
            assert_eq!(mapped.device(), "cam");
        }
    }

    #[test]
    fn glib_errors_are_classified_by_domain() {
        let timeout = glib::Error::new(aravis::DeviceError::Timeout, "no ack");
        assert!(matches!(AravisError::from_glib("cam", "read", &timeout), AravisError::Link { .. }));
        let missing = glib::Error::new(aravis::GcError::NodeNotFound, "no Gain");
        assert!(matches!(AravisError::from_glib("cam", "gain", &missing), AravisError::Missing { .. }));
        let other = glib::Error::new(glib::FileError::Noent, "x");
        assert!(matches!(AravisError::from_glib("cam", "op", &other), AravisError::Refused { code: -1, .. }));
    }
}
