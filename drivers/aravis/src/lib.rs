//! GenICam / GigE Vision cameras through Debian's libaravis (the `aravis` crate).
//!
//! [`AravisCamera`] implements vilcap's `Camera` (with `Lifecycle` and `CameraRead`):
//! open by device id or address at configure, exposure in seconds, gain, pixel format
//! (the unpacked Mono / BayerRG / RGB formats that map onto `vilcap_api::PixelFormat`;
//! others refused as typed errors) and ROI, checked against what the camera declares;
//! streaming in software-trigger mode with a pool of buffers, one exposure per grab;
//! frames carry the buffer's frame id as `sequence_number` and its timestamp as
//! `device_timestamp_secs`. Lost or incomplete frames and timeouts are typed
//! ([`AravisError`]) and never returned as data.
//!
//! Tested end to end against `arv-fake-gv-camera-0.8` (aravis-tools), which the tests
//! start on a loopback address; see tests/fake_gv/.

mod camera;
mod capabilities;
mod config;
mod error;
mod frame_id;
mod pixel;
mod stream;
mod system;

pub use camera::AravisCamera;
pub use config::AravisConfig;
pub use error::AravisError;
pub use pixel::{FormatEntry, TABLE as PIXEL_FORMATS};
pub use stream::StreamStatistics;
pub use system::{discover, identify, DiscoveredCamera, Identity};
