//! The twin's devices: the device contracts on top of the simulated world, coupled.
//!
//! A [`TwinCamera`] renders what the rig shows at the moment it exposes: the board's
//! pose from the pan/tilt (through a [`BoardPoseSource`], which the caller builds from
//! whichever pan/tilt runs — the plain simulator or a protocol simulator behind its real
//! driver — and the true kinematics) and the frame on the screen (from the
//! [`ScreenTimeline`] a [`TwinProjector`] records). The picture comes from a
//! [`SceneRenderer`] (the near-field rig renderer, `rig`), the counts from the sensor
//! model (`sensor`), the noise from the run seed and the exposure's clock time alone.
//!
//! Timing is on the engine's clock: the projector shows a frame after its latency (the
//! wrapped projector's), the camera's exposure spans `[t0, t0 + Δt]` and a pattern change
//! inside it mixes both patterns by time (a late frame), readout follows.
//!
//! Fault knobs (handles, for tests and dry runs): dropped frames (the camera skips a
//! frame: the next one arrives a frame period later, its sequence number jumps), late
//! frames (the projector reports the flip but the screen changes one or more refreshes
//! later, so the camera still sees the previous pattern), corrupted frames (an
//! incomplete buffer, a typed error), timeouts (no frame at all) and disconnects /
//! reconnects (every call a transport error until reconnected).

mod camera;
mod faults;
mod lamp;
mod projector;
mod render_cache;
mod scene;
mod screen_timeline;

#[cfg(test)]
mod tests;

pub use camera::{TwinCamera, TwinCameraConfig, TwinCameraState};
pub use faults::{CameraFaults, TwinCameraHandle};
pub use lamp::LampModel;
pub use projector::{TwinProjector, TwinProjectorHandle};
pub use scene::{BoardPoseSource, FixedPose, RenderRequest, SceneRenderer};
pub use screen_timeline::{ScreenInterval, ScreenTimeline};
