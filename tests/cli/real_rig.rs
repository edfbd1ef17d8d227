//! Captures on rigs whose pan/tilt is a real protocol driver talking to its simulator
//! over a pseudo-terminal (FLIR PTU, Dynamixel), with the headless projector: the
//! binary runs the real drivers, and the run folder keeps the device traffic.

use crate::support::{only_run, vilcap_cmd_in};
use std::path::Path;
use std::sync::Arc;
use vilcap_api::{Clock, WallClock};
use vilcap_scene::ContentHash;

const SEQUENCE: &str = r#"format_version = 1
name = "real-rig"
rig = "bench"
seed = 4
settle_secs = 0.05
speed_deg_per_sec = 20.0
accel_deg_per_sec2 = 80.0

[[patterns]]
name = "white"
drive = [1.0, 1.0, 1.0]
exposure_secs = 0.01
weight = 1.0

[[segments]]
kind = "views"
views_deg = [[-6.0, 0.0], [6.0, 3.0]]
"#;

/// A rig folder `<root>/bench/` with a calibration file and a rig file naming it.
fn write_rig(root: &Path, pan_tilt_table: &str, projector_driver: &str) {
    let dir = root.join("bench");
    std::fs::create_dir_all(&dir).unwrap();
    let calibration = b"format_version = 1\nrig = \"bench\"\n";
    std::fs::write(dir.join("calibration.toml"), calibration).unwrap();
    write_rig_file(&dir, pan_tilt_table, projector_driver, &ContentHash::of(calibration));
}

/// The rig file of `write_rig`, naming `calibration.toml` by `calibration_sha256`.
fn write_rig_file(dir: &Path, pan_tilt_table: &str, projector_driver: &str, calibration_sha256: &ContentHash) {
    let rig = format!(
        r#"format_version = 1
name = "bench"
calibration_file = "calibration.toml"
calibration_sha256 = "{}"

[pan_tilt]
{pan_tilt_table}
backlash_approach_deg = 1.0
torque_after_run = "hold"
park_pan_deg = 0.0
park_tilt_deg = 0.0

[projector]
driver = "{projector_driver}"
width_px = 64
height_px = 48
refresh_hz = 60.0
latency_frames = 1

[[cameras]]
name = "cam0"
driver = "sim"
width_px = 32
height_px = 24
bit_depth = 12
pedestal_counts = 64.0
exposure_min_secs = 0.0001
exposure_max_secs = 1.0
gain_min_db = 0.0
gain_max_db = 12.0
pixel_formats = ["mono16"]
readout_secs = 0.005
position_m = [0.0, -1.0, 0.3]
forward = [0.0, 1.0, -0.3]
"#,
        calibration_sha256
    );
    std::fs::write(dir.join("rig.toml"), rig).unwrap();
}

fn capture(root: &Path) -> std::path::PathBuf {
    let seq = root.join("real-rig.toml");
    std::fs::write(&seq, SEQUENCE).unwrap();
    let runs = root.join("runs");
    let out = vilcap_cmd_in(&runs, root, &["capture", seq.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "capture: {}", String::from_utf8_lossy(&out.stderr));
    let run = only_run(&runs);
    let journal = std::fs::read_to_string(run.join("journal.jsonl")).unwrap();
    assert!(journal.lines().last().unwrap().contains("\"exit_status\":\"done\""), "{journal}");
    run
}

#[test]
fn a_capture_drives_the_flir_simulator_through_the_real_driver_and_logs_the_wire() {
    let tmp = tempfile::tempdir().unwrap();
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let sim = vilcap_ptu_flir::spawn(vilcap_ptu_flir::SimConfig { homing_secs: 0.2, ..Default::default() }, clock).unwrap();
    write_rig(
        tmp.path(),
        &format!(
            "driver = \"flir-ptu\"\nport = \"{}\"\nbaud = 9600\npan_min_deg = -150.0\npan_max_deg = 150.0\ntilt_min_deg = -45.0\ntilt_max_deg = 30.0\nmax_speed_deg_per_sec = 30.0\nmax_accel_deg_per_sec2 = 100.0",
            sim.slave_path()
        ),
        "headless",
    );
    let out = vilcap_cmd_in(&tmp.path().join("runs"), tmp.path(), &["devices", "--rig", "bench"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "devices: {}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let run = capture(tmp.path());
    let wire = std::fs::read_to_string(run.join("wire.log")).unwrap();
    assert!(wire.contains(" > ") && wire.contains(" < "), "both directions are logged");
    assert!(wire.contains("|PP"), "position commands are on the wire: {}", &wire[..wire.len().min(400)]);
    let state = sim.state();
    assert_eq!((state.pan_pos, state.tilt_pos), (0, 0), "parked at the end: {state:?}");
}

#[test]
fn a_capture_drives_the_dynamixel_simulator_through_the_real_driver() {
    let tmp = tempfile::tempdir().unwrap();
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let sim = vilcap_dynamixel::spawn(vilcap_dynamixel::SimConfig::default(), clock).unwrap();
    write_rig(
        tmp.path(),
        &format!(
            "driver = \"dynamixel\"\nport = \"{}\"\nbaud = 57600\npan_min_deg = -80.0\npan_max_deg = 80.0\ntilt_min_deg = -45.0\ntilt_max_deg = 30.0\nmax_speed_deg_per_sec = 60.0\nmax_accel_deg_per_sec2 = 120.0",
            sim.slave_path()
        ),
        "sim",
    );
    let run = capture(tmp.path());
    let wire = std::fs::read_to_string(run.join("wire.log")).unwrap();
    assert!(wire.contains("FF FF FD 00"), "Protocol 2.0 packets are on the wire");
    assert!((sim.present_position(1).unwrap() - 2048).abs() <= 2, "pan parked at zero");
}

const PLAIN_PAN_TILT: &str = "driver = \"sim\"\npan_min_deg = -150.0\npan_max_deg = 150.0\ntilt_min_deg = -45.0\ntilt_max_deg = 30.0\nmax_speed_deg_per_sec = 60.0\nmax_accel_deg_per_sec2 = 120.0";

const PROBE_SEQUENCE: &str = r#"format_version = 1
name = "probe-capture"
rig = "bench"
seed = 4
settle_secs = 0.05
speed_deg_per_sec = 20.0
accel_deg_per_sec2 = 80.0

[probe]
source = "sky"
levels = [0, 0]
latlong_width_px = 64

[[patterns]]
name = "level 0"
probe_level = 0
exposure_secs = 0.05
weight = 1.0

[[patterns]]
name = "black"
drive = [0.0, 0.0, 0.0]
exposure_secs = 0.05
weight = -1.0

[[segments]]
kind = "views"
views_deg = [[-6.0, 0.0], [6.0, 3.0]]
"#;

/// A calibration of the bench rig as a perfect calibration would hold it: the twin's
/// truth for a 64 × 48 projector (screen, projector response, cam0's mixing), ideal
/// pan/tilt kinematics; `keep_screen` false leaves the screen out.
fn save_bench_calibration(dir: &Path, keep_screen: bool) -> ContentHash {
    use vilcap_twin::rig::{PreparedRig, RigWorld, TruthOptions};
    let world = RigWorld {
        projector: RigWorld::default_projector(64, 48).unwrap(),
        cameras: vec![RigWorld::default_camera("cam0", 32, 24, 0.6, [0.35, 0.92, -0.25]).unwrap()],
        ..RigWorld::default()
    };
    let mut set = PreparedRig::new(world)
        .unwrap()
        .true_calibration(&TruthOptions { rig_name: "bench".into(), counts_per_sec_per_radiance_rel: 1.0, ..Default::default() })
        .unwrap();
    set.pan_tilt = Some(vilcap_scene::calibration::PanTiltKinematics::ideal());
    if !keep_screen {
        set.screen = None;
    }
    set.save(dir, "calibration").unwrap().content_hash
}

/// `PROBE_SEQUENCE` captured on the bench rig (plain pan/tilt, projector and camera
/// through the real-rig path) with `save_bench_calibration(keep_screen)`.
fn probe_capture(keep_screen: bool) -> (tempfile::TempDir, std::process::Output) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bench");
    std::fs::create_dir_all(&dir).unwrap();
    let hash = save_bench_calibration(&dir, keep_screen);
    write_rig_file(&dir, PLAIN_PAN_TILT, "sim", &hash);
    let seq = tmp.path().join("probe-capture.toml");
    std::fs::write(&seq, PROBE_SEQUENCE).unwrap();
    let out = vilcap_cmd_in(&tmp.path().join("runs"), tmp.path(), &["capture", seq.to_str().unwrap()]).output().unwrap();
    (tmp, out)
}

#[test]
fn a_capture_composes_its_probe_frames_from_the_rig_calibration_file() {
    let (tmp, out) = probe_capture(true);
    let runs = tmp.path().join("runs");
    assert_eq!(out.status.code(), Some(0), "capture: {}", String::from_utf8_lossy(&out.stderr));
    let run = only_run(&runs);
    let journal = std::fs::read_to_string(run.join("journal.jsonl")).unwrap();
    assert!(journal.lines().last().unwrap().contains("\"exit_status\":\"done\""), "{journal}");
    // H = level 0 − black: the plain simulated camera (coupled to the plain simulated
    // projector) sees each frame's mean drive, so H follows the composed sky (0.3 … 1
    // at level 0): about 18 000 counts/s here, against a black frame's noise of tens.
    let means: Vec<f64> = journal
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|d| d.pointer("/data/mean_value").and_then(|v| v.as_f64()))
        .collect();
    eprintln!("pose means {means:?}");
    assert_eq!(means.len(), 2, "a pose result per pose: {journal}");
    assert!(means.iter().all(|m| *m > 1000.0), "the sky lit both poses: {means:?}");
    // The sky is shown at level 0 at both poses (not skipped: it is not black there).
    let probe_frames = journal.lines().filter(|l| l.contains("\"kind\":\"frame\"") && l.contains("\"pattern\":0,")).count();
    assert!(probe_frames >= 2, "a probe frame per pose: {journal}");
}

#[test]
fn a_probe_capture_on_a_calibration_without_a_screen_stops_before_moving_naming_file_and_table() {
    let (tmp, out) = probe_capture(false);
    let runs = tmp.path().join("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "bad input: {err}");
    assert!(err.contains("calibration.toml") && err.contains("`screen`"), "names the file and the table: {err}");
    // Refused with the plan, before a run folder exists (nothing shown, nothing moved).
    assert!(vilcap::records::RunDir::list(&runs).map_or(true, |r| r.is_empty()), "no run was started");
    // `plan --capture` says the same before the capture day.
    let seq = tmp.path().join("probe-capture.toml");
    let plan = vilcap_cmd_in(&runs, tmp.path(), &["plan", "--capture", seq.to_str().unwrap()]).output().unwrap();
    assert_eq!(plan.status.code(), Some(2), "{}", String::from_utf8_lossy(&plan.stderr));
    assert!(String::from_utf8_lossy(&plan.stderr).contains("`screen`"));
}
