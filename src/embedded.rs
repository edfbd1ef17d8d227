//! The embedded default: the demo sequence and the plain simulated rig it runs on, so
//! `vilcap dry-run` works on a fresh machine with no other input.

pub const DEMO_SEQUENCE_NAME: &str = "embedded:sequences/demo.toml";
pub const DEMO_SEQUENCE: &str = include_str!("../sequences/demo.toml");
pub const SIM_RIG_NAME: &str = "embedded:calibration/sim/rig.toml";
pub const SIM_RIG: &str = include_str!("../calibration/sim/rig.toml");
pub const SIM_CALIBRATION: &[u8] = include_bytes!("../calibration/sim/calibration.toml");
