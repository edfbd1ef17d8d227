//! The official ROBOTIS Python SDK against the simulator: ordinary traffic from an
//! independent implementation of the protocol. One test in its own binary, because
//! the SDK's reply timeout is tight and must not share the cores with other tests.

use std::process::Command;
use std::sync::Arc;
use vilcap_api::WallClock;
use vilcap_dynamixel::{spawn, SimConfig};

const PYTHON: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../.venv/bin/python");
const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/sdk_peer.py");

#[test]
fn the_official_python_sdk_drives_the_simulator() {
    assert!(std::path::Path::new(PYTHON).exists(), "{PYTHON} is missing: run scripts/setup.sh (it installs pyserial 3.5 and dynamixel-sdk 4.1.0)");
    let sim = spawn(SimConfig::default(), Arc::new(WallClock::new())).expect("simulator starts");
    let out = Command::new(PYTHON).arg(SCRIPT).arg(sim.slave_path()).output().expect("python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "sdk_peer.py failed ({}):\n{stdout}\n{stderr}", out.status);
    assert!(stdout.contains("all checks passed"), "{stdout}");
    assert_eq!(sim.goal_position(2), Some(1600), "the SDK's sync write reached servo 2");
}
