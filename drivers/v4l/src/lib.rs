//! V4L2 cameras (Linux `/dev/video*`: UVC webcams, MIPI sensors, machine-vision USB
//! cameras with a V4L2 driver) through the `v4l` crate.
//!
//! [`V4lCamera`] implements vilcap's `Camera` (with `Lifecycle` and `CameraRead`):
//! open the node by path at configure (`/dev/video0`, or better a stable
//! `/dev/v4l/by-id/...` link), exposure in seconds through
//! `V4L2_CID_EXPOSURE_ABSOLUTE` (100 µs units) with automatic exposure switched to
//! manual, gain through `V4L2_CID_GAIN` where the configuration says how many dB a unit
//! is ([`GainScale`]; V4L2 leaves the unit to each driver), pixel format and frame
//! size (`VIDIOC_S_FMT`), mmap streaming with a pool of buffers. Frames carry the
//! buffer's sequence number and its timestamp (`device_timestamp_secs`, CLOCK_MONOTONIC).
//! Requests outside what the device declares, corrupt buffers (`V4L2_BUF_FLAG_ERROR`),
//! lost frames (a sequence gap while the kernel had free buffers) and timeouts are
//! typed ([`V4lError`], mapped to `vilcap_api::DeviceError` naming the device) and
//! never returned as data.
//!
//! # Formats
//! Measurement needs the sensor's linear counts, so only these are taken
//! ([`formats::ACCEPTED`]): `GREY` (Mono8), `Y16 ` (Mono16), `Y12 `/`Y10 ` (Mono16 with
//! bit depth 12/10: unpacked samples in 16-bit little-endian containers), `RGGB`
//! (8-bit RGGB Bayer, widened to BayerRggb16 with bit depth 8) and `RG16`/`RG12`/`RG10`
//! (BayerRggb16, bit depth 16/12/10). Samples are as delivered: nothing is masked,
//! `bit_depth` says which bits are significant; line padding (`bytesperline`) is
//! skipped and a short buffer is an error, never a truncated frame ([`convert`]).
//! Refused on purpose, with the reason in the error ([`formats::REFUSED`]): YUV
//! (`YUYV`, ...: matrixed from RGB and usually gamma-encoded), MJPEG/JPEG/H.264 (lossy,
//! tone-mapped), 8-bit RGB (demosaiced, usually gamma-encoded), packed MIPI formats,
//! and `BA81`, which is 8-bit Bayer in *BGGR* order (V4L2_PIX_FMT_SBGGR8): taking it as
//! RGGB would swap red and blue.
//!
//! # ROI
//! V4L2 has no general region of interest: the ROI is the frame size, at the origin,
//! and must be a size the device lists for the format (`VIDIOC_ENUM_FRAMESIZES`);
//! others are refused naming the reason and the listed sizes. (`VIDIOC_S_SELECTION`
//! cropping is not used: the v4l crate does not expose it.)
//!
//! # Grabs
//! V4L2 cameras free-run, so a grab must not return a frame that was already queued,
//! or already exposing, when it was asked for. Frames whose earliest possible exposure
//! start (from the buffer timestamp) precedes the request are discarded, and after an
//! exposure or gain change a further [`V4lConfig::settle_frames`] fresh frames are
//! discarded, since sensors apply a setting a frame or two late and V4L2 does not say
//! which frame has it. The details are in [`timing`].
//!
//! # Tests
//! The pure parts (conversion, the format table, exposure units, configuration,
//! error mapping, grab and sequence rules, lifecycle refusals, a device path that does
//! not exist) are tested everywhere. Streaming from a real device runs only where
//! `VILCAP_V4L2_DEVICE=/dev/videoN` names one (tests/v4l/hardware.rs runs the camera
//! compliance suite against it); CI machines have no `/dev/video*` and cannot create
//! one (no v4l2loopback or vivid module), so there it reports that it did not run.

mod camera;
mod config;
pub mod controls;
pub mod convert;
mod enumerate;
mod error;
pub mod formats;
mod stream;
pub mod timing;

pub use camera::V4lCamera;
pub use config::{GainScale, V4lConfig};
pub use convert::{convert, ConvertError, RawImage, Samples};
pub use enumerate::{enumerate, identify, NodeInfo, VideoNode};
pub use error::V4lError;
pub use formats::{classify, DeviceFormat, FormatEntry, FrameSizes};
