//! Device contracts for vilcap.
//!
//! Traits by capability (pan/tilt, camera, projector, fiducial tracker), one lifecycle
//! for every device, the frame and pose types that cross the boundary, the clock that
//! owns time, and errors typed by cause. Drivers (real and simulated) implement these;
//! the engine drives them. Nothing here knows the engine.

pub mod camera;
pub mod clock;
pub mod compliance;
pub mod error;
pub mod frame;
pub mod frame_code;
pub mod lifecycle;
pub mod noise_seed;
pub mod pan_tilt;
pub mod projector;
pub mod sim_control;
pub mod tracker;
pub mod transport;

pub use camera::{Camera, CameraRead, CameraSettings, Roi};
pub use clock::{Clock, ClockTime, VirtualClock, WallClock};
pub use error::{DeviceError, DeviceResult};
pub use frame::{Frame, FrameMeta, PixelFormat};
pub use frame_code::{cell_core_samples, read_code, CodeCheck, CodeReading, CodeView, FrameCodeError, FrameCodeLayout, PixelRect};
pub use noise_seed::noise_seed;
pub use lifecycle::{Active, DeviceInfo, Inactive, Lifecycle, LifecycleState, TransitionFailed, Unconfigured};
pub use pan_tilt::{move_duration_secs, trapezoid_duration_secs, trapezoid_position_rad, AxisLimits, MotionStatus, MoveCommand, PanTilt, PanTiltLimits, PanTiltPosition, PanTiltRead};
pub use projector::{FrameContent, Presentation, PresentationSource, Projector, ProjectorFrame, ProjectorRead};
pub use sim_control::{SimCameraControl, SimCameraHandle, SimCameraState, SimProjectorControl};
pub use tracker::{BoardPose, FiducialTracker};
pub use transport::{Logged, Transport, WireLog};
