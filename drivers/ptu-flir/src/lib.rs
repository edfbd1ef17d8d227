//! FLIR / Directed Perception PTU ASCII protocol: driver and pseudo-terminal simulator.
//!
//! `protocol` formats commands, `reply` splits and parses replies, `link` keeps one
//! request in step with one reply, `configure` brings a unit up, `driver` is the
//! vilcap pan/tilt, `simulator` serves a unit on a pseudo-terminal.

pub mod config;
pub mod configure;
pub mod driver;
pub mod link;
pub mod protocol;
pub mod reply;
pub mod simulator;
pub mod unit;
pub mod units;

pub use config::FlirConfig;
pub use driver::FlirPtu;
pub use protocol::Delimiter;
pub use simulator::{serve_forever, spawn, SimConfig, SimHandle, SimState};
pub use unit::{Axis, AxisFacts, UnitFacts};
pub use units::Resolution;
