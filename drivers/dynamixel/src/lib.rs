//! ROBOTIS Dynamixel Protocol 2.0 pan/tilt: codec, driver and pseudo-terminal simulator.
//!
//! The codec is written here rather than taken from the `dynamixel2` crate: that
//! crate owns its serial port through its own bus type, while the driver must run on
//! vilcap's [`vilcap_api::Transport`] (wire log, pty) and the simulator needs the
//! device side of the same codec.

pub mod control_table;
pub mod crc;
pub mod decoder;
pub mod driver;
mod link;
pub mod packet;
pub mod sim_servo;
pub mod simulator;
pub mod stuffing;

pub use driver::{DynamixelConfig, DynamixelPanTilt};
pub use simulator::{serve_forever, spawn, ServoConfig, SimConfig, SimHandle};
