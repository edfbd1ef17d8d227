//! Plain simulated devices: commands mirrored to states with timing, on the engine's
//! clock, behind the same traits the real drivers and the digital twin implement.
//!
//! They are coupled as ophyd's simulated devices are: the camera's picture depends on
//! where the simulated pan/tilt is and what the simulated projector shows. Each device
//! has a handle through which tests read its state (device states, not logs) and
//! inject faults (a cut link, a stall).

mod camera;
mod noise;
mod pan_tilt;
mod projector;
mod rig;
mod world;

pub use camera::{PlainCameraHandle, SimCamera};
pub use vilcap_api::{SimCameraHandle, SimCameraState};
pub use pan_tilt::{SimPanTilt, SimPanTiltHandle, SimPanTiltState};
pub use projector::{SimProjector, SimProjectorHandle};
pub use rig::{build_sim_rig, default_physics, rig_limits, SimDevices, SimHandles};
pub use world::SimWorld;
