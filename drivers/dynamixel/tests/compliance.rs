//! The driver over a real serial transport (a pty slave) against the simulator: the
//! shared pan/tilt compliance suite, and each injected fault giving its named error.

use std::sync::Arc;
use std::time::Duration;
use vilcap_api::compliance::PanTiltSuite;
use vilcap_api::{Clock, ClockTime, Lifecycle, MotionStatus, MoveCommand, PanTilt, PanTiltRead, VirtualClock, WallClock};
use vilcap_dynamixel::control_table::{position_to_rad, POSITIONS_PER_TURN};
use vilcap_dynamixel::{spawn, DynamixelConfig, DynamixelPanTilt, SimConfig, SimHandle};
use vilcap_serial::open_serial;

const BAUD: u32 = 57600;
const REPLY_TIMEOUT_SECS: f64 = 0.2;
/// A few encoder steps.
const TOLERANCE_RAD: f64 = 3.0 * std::f64::consts::TAU / POSITIONS_PER_TURN;

fn sim() -> SimHandle {
    spawn(SimConfig::default(), Arc::new(WallClock::new())).expect("simulator starts")
}

fn driver_at(sim: &SimHandle, baud: u32) -> DynamixelPanTilt {
    let transport = open_serial("pan_tilt", sim.slave_path(), baud).expect("pty slave opens");
    let mut config = DynamixelConfig::new("pan_tilt", 1, 2);
    config.reply_timeout_secs = REPLY_TIMEOUT_SECS;
    DynamixelPanTilt::new(config, Box::new(transport))
}

fn configured(sim: &SimHandle) -> DynamixelPanTilt {
    let mut d = driver_at(sim, BAUD);
    d.on_configure().expect("configure");
    d
}

fn pan_rad_of(sim: &SimHandle) -> f64 {
    position_to_rad(sim.present_position(1).expect("servo 1"), 2048)
}

#[test]
fn the_driver_passes_the_pan_tilt_compliance_suite() {
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let sim = spawn(SimConfig::default(), clock.clone()).expect("simulator starts");
    let suite = PanTiltSuite { clock, tolerance_rad: TOLERANCE_RAD, move_bound_secs: 10.0 };
    suite.run(Box::new(driver_at(&sim, BAUD))).expect("compliance");
}

#[test]
fn configure_reads_models_firmware_and_the_position_limits() {
    let sim = sim();
    let d = configured(&sim);
    let info = d.info();
    assert!(info.model.contains("XM430-W350 (model 1020)") && info.model.contains("XL430-W250 (model 1060)"), "{info:?}");
    assert_eq!(info.firmware, "pan 45, tilt 45");
    let hard = d.hard_limits();
    // The simulator's limits are positions 1024..3072: ±90°.
    assert!((hard.pan.max_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{hard:?}");
    assert!((hard.tilt.min_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{hard:?}");
    assert_eq!(d.soft_limits(), hard);
}

#[test]
fn activation_holds_the_present_position_although_the_stale_goal_differs() {
    let sim = sim();
    // The simulated servos power up with Goal Position 2048 and present 2148/1998.
    let mut d = configured(&sim);
    d.on_activate().expect("activate");
    assert_eq!(sim.goal_position(1), Some(2148));
    assert_eq!(sim.goal_position(2), Some(1998));
    assert_eq!(sim.torque_enabled(1), Some(true));
    assert_eq!(sim.moving(1), Some(false));
}

#[test]
fn garbage_before_a_reply_is_skipped() {
    let sim = sim();
    let d = configured(&sim);
    sim.set_garbage(true);
    let p = d.position().expect("the reply behind the garbage is found");
    assert!((p.pan_rad - pan_rad_of(&sim)).abs() < 1e-9);
}

#[test]
fn silence_is_a_timeout_and_the_link_recovers() {
    let sim = sim();
    let d = configured(&sim);
    sim.set_silent(true);
    let e = d.position().expect_err("no reply");
    assert_eq!(e.cause(), "timeout", "{e}");
    sim.set_silent(false);
    assert!(d.position().is_ok());
}

#[test]
fn a_late_reply_is_a_timeout_and_is_not_taken_for_the_next_answer() {
    let sim = sim();
    let d = configured(&sim);
    let handled = sim.packets_handled();
    // Ten times the driver's reply bound.
    sim.set_reply_delay_secs(10.0 * REPLY_TIMEOUT_SECS);
    let e = d.position().expect_err("the reply comes after the bound");
    assert_eq!(e.cause(), "timeout", "{e}");
    sim.set_reply_delay_secs(0.0);
    // Move servo 1 by hand (torque is off) while the late, now stale, reply is on its way.
    assert!(sim.turn_by_hand(1, 2600));
    assert!(sim.wait_for_packets(handled + 1, Duration::from_secs(10)), "the late reply was sent");
    let p = d.position().expect("the next request is answered");
    assert!((p.pan_rad - position_to_rad(2600, 2048)).abs() < 1e-9, "got the stale reply: {p:?}");
}

#[test]
fn a_baud_mismatch_is_a_timeout() {
    let sim = sim();
    let mut d = driver_at(&sim, 115200);
    let e = d.on_configure().expect_err("the servos do not hear 115200 baud");
    assert_eq!(e.cause(), "timeout", "{e}");
    sim.set_baud(115200);
    d.on_configure().expect("the same link works once the rates agree");
}

#[test]
fn one_corrupted_reply_is_retried_and_persistent_corruption_is_malformed() {
    let sim = sim();
    let d = configured(&sim);
    sim.corrupt_next_replies(1);
    assert!(d.position().is_ok(), "one CRC failure is retried");
    sim.corrupt_next_replies(100);
    let e = d.position().expect_err("corrupted every time");
    assert_eq!(e.cause(), "malformed-reply", "{e}");
}

#[test]
fn a_stall_is_reported_as_a_fault() {
    let sim = sim();
    let mut d = configured(&sim);
    d.on_activate().expect("activate");
    d.start_move(&MoveCommand { pan_rad: 1.0, tilt_rad: 0.0, speed_rad_per_sec: 0.5, accel_rad_per_sec2: 1.0 }).expect("move");
    assert!(matches!(d.motion_status().expect("status"), MotionStatus::Moving { .. }));
    sim.set_stall(true);
    match d.motion_status().expect("status") {
        MotionStatus::Fault { message } => assert!(message.contains("overload") && message.contains("ID 1"), "{message}"),
        other => panic!("expected a fault, got {other:?}"),
    }
}

#[test]
fn a_move_outside_the_soft_limits_is_refused_before_the_bus() {
    let sim = sim();
    let mut d = configured(&sim);
    d.on_activate().expect("activate");
    let handled = sim.packets_handled();
    let e = d.start_move(&MoveCommand { pan_rad: 2.0, tilt_rad: 0.0, speed_rad_per_sec: 0.5, accel_rad_per_sec2: 1.0 }).expect_err("beyond 90°");
    assert_eq!(e.cause(), "limit", "{e}");
    assert_eq!(sim.packets_handled(), handled, "nothing was sent");
}

#[test]
fn a_finalized_driver_refuses_bus_access() {
    let sim = sim();
    let mut d = configured(&sim);
    d.on_finalize().expect("finalize");
    assert_eq!(d.position().expect_err("link released").cause(), "wrong-state");
}

#[test]
fn motion_follows_the_injected_clock_not_the_wall() {
    let clock = VirtualClock::new();
    let sim = spawn(SimConfig::default(), Arc::new(clock.clone())).expect("simulator starts");
    let mut d = configured(&sim);
    d.on_activate().expect("activate");
    // 1 rad at 0.5 rad/s: about 2.2 s of motion, which no wall time elapses here.
    d.start_move(&MoveCommand { pan_rad: 1.0, tilt_rad: -0.5, speed_rad_per_sec: 0.5, accel_rad_per_sec2: 2.0 }).expect("move");
    assert!(matches!(d.motion_status().expect("status"), MotionStatus::Moving { .. }));
    clock.set_time(clock.now().plus_secs(1.0)).expect("nobody sleeps");
    match d.motion_status().expect("status") {
        MotionStatus::Moving { progress } => assert!(progress > 0.2 && progress < 0.8, "progress {progress}"),
        other => panic!("expected motion part-way, got {other:?}"),
    }
    clock.set_time(ClockTime::from_secs_f64(60.0)).expect("nobody sleeps");
    assert_eq!(d.motion_status().expect("status"), MotionStatus::Idle);
    let p = d.position().expect("position");
    assert!((p.pan_rad - 1.0).abs() <= TOLERANCE_RAD && (p.tilt_rad + 0.5).abs() <= TOLERANCE_RAD, "{p:?}");
}

/// The same suite on a real pair of servos, when `VILCAP_HW_DYNAMIXEL_PORT` names the
/// bus (`VILCAP_HW_DYNAMIXEL_BAUD`, 57600 by default; IDs 1 and 2). The unit moves.
#[test]
fn the_driver_passes_the_compliance_suite_on_real_hardware_when_a_port_is_named() {
    let Ok(port) = std::env::var("VILCAP_HW_DYNAMIXEL_PORT") else {
        eprintln!("real-hardware compliance not run: VILCAP_HW_DYNAMIXEL_PORT is not set");
        return;
    };
    let baud = std::env::var("VILCAP_HW_DYNAMIXEL_BAUD").ok().and_then(|b| b.parse().ok()).unwrap_or(57600);
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let link = open_serial("pan_tilt", &port, baud).unwrap();
    let driver = DynamixelPanTilt::new(DynamixelConfig::new("pan_tilt", 1, 2), Box::new(link));
    let step = std::f64::consts::TAU / POSITIONS_PER_TURN;
    PanTiltSuite { clock, tolerance_rad: 3.0 * step, move_bound_secs: 120.0 }.run(Box::new(driver)).unwrap();
}
