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

/// The same suite on a real unit, when `VILCAP_HW_FLIR_PORT` names its port (and
/// `VILCAP_HW_FLIR_BAUD` its baud, 9600 by default). The unit moves: clear its range.
#[test]
fn the_flir_driver_passes_the_compliance_suite_on_real_hardware_when_a_port_is_named() {
    let Ok(port) = std::env::var("VILCAP_HW_FLIR_PORT") else {
        eprintln!("real-hardware compliance not run: VILCAP_HW_FLIR_PORT is not set");
        return;
    };
    let baud = std::env::var("VILCAP_HW_FLIR_BAUD").ok().and_then(|b| b.parse().ok()).unwrap_or(9600);
    let clock = wall();
    let link = vilcap_serial::open_serial("pan_tilt", &port, baud).unwrap();
    let ptu = vilcap_ptu_flir::FlirPtu::new("pan_tilt", Box::new(link), clock.clone(), vilcap_ptu_flir::FlirConfig::default());
    PanTiltSuite { clock, tolerance_rad: 3.0 * Resolution { arcsec_per_position: 185.1428 }.rad_per_position(), move_bound_secs: 120.0 }
        .run(Box::new(ptu))
        .unwrap();
}
