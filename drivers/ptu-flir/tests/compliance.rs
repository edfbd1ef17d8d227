//! The driver over a real serial port (the simulator's pty, opened with serialport at
//! 9600 baud) passes the shared pan/tilt compliance suite, on the wall clock.

mod common;

use common::{driver, quick_driver, sim, wall};
use vilcap_api::compliance::PanTiltSuite;
use vilcap_ptu_flir::{Resolution, SimConfig};

#[test]
fn the_flir_driver_over_its_simulator_passes_the_pan_tilt_compliance_suite() {
    let clock = wall();
    // Fast enough that the suite takes a few seconds; the 0.3 s halt still lands mid-move.
    let config = SimConfig { homing_secs: 0.0, max_speed_pos_per_sec: 2000, initial_pan_pos: 40, initial_tilt_pos: -20, ..SimConfig::default() };
    let step_rad = Resolution { arcsec_per_position: config.arcsec_per_position }.rad_per_position();
    let unit = sim(config, clock.clone());
    let ptu = driver(&unit, clock.clone(), quick_driver());
    let suite = PanTiltSuite { clock, tolerance_rad: 3.0 * step_rad, move_bound_secs: 20.0 };
    suite.run(Box::new(ptu)).unwrap();
    let commands = unit.state().commands;
    assert!(commands.iter().any(|c| c == "H"), "the halt reached the unit");
    assert!(!commands.iter().any(|c| c == "R"), "home never recalibrates: {commands:?}");
}
