//! `vilcap sim pan-tilt --protocol …` on its own: it prints its pseudo-terminal's path
//! and serves the protocol there (wall time) until stopped.

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::sync::Arc;
use vilcap_api::{Clock, Lifecycle, PanTiltRead, Unconfigured, WallClock};

fn serve(protocol: &str) -> (std::process::Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vilcap"))
        .args(["sim", "pan-tilt", "--protocol", protocol])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    (child, line.trim().to_string())
}

#[test]
fn the_standalone_dynamixel_simulator_answers_the_real_driver_on_the_path_it_prints() {
    let (mut child, path) = serve("dynamixel");
    assert!(path.starts_with("/dev/pts/"), "{path}");
    let link = vilcap_serial::open_serial("pan_tilt", &path, 57600).unwrap();
    let driver = vilcap_dynamixel::DynamixelPanTilt::new(vilcap_dynamixel::DynamixelConfig::new("pan_tilt", 1, 2), Box::new(link));
    let inactive = Unconfigured::new(driver).configure().map_err(|f| f.error).unwrap();
    assert!(inactive.info().model.contains("XM430"), "{:?}", inactive.info());
    assert!(inactive.position().is_ok());
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn the_standalone_flir_simulator_answers_the_real_driver_on_the_path_it_prints() {
    let (mut child, path) = serve("flir");
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let link = vilcap_serial::open_serial("pan_tilt", &path, 9600).unwrap();
    let driver = vilcap_ptu_flir::FlirPtu::new("pan_tilt", Box::new(link), clock, vilcap_ptu_flir::FlirConfig::default());
    // Configure waits out the simulated power-on banner and homing.
    let inactive = Unconfigured::new(driver).configure().map_err(|f| f.error).unwrap();
    let limits = inactive.hard_limits();
    assert!((limits.pan.max_rad.to_degrees() - 158.9).abs() < 0.2, "limits read from the unit: {limits:?}");
    child.kill().unwrap();
    child.wait().unwrap();
}
