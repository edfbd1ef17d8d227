//! Transcript tests: the driver (and the bare request/reply link) against the
//! simulated unit on a pseudo-terminal, one behaviour or injected fault each.

mod common;

use common::{driver, driver_at, is_set, quick_driver, quick_unit, sim, wall};
use std::sync::Arc;
use vilcap_api::{Clock, DeviceError, Lifecycle, MotionStatus, MoveCommand, PanTilt, PanTiltRead, VirtualClock};
use vilcap_ptu_flir::link::Link;
use vilcap_ptu_flir::reply::{first_integer, refusal_error, Reply};
use vilcap_ptu_flir::{Axis, Delimiter, FlirConfig, FlirPtu, Resolution, SimConfig};

fn configured(ptu: &mut FlirPtu) {
    ptu.on_configure().expect("configure");
}

fn active(ptu: &mut FlirPtu) {
    configured(ptu);
    ptu.on_activate().expect("activate");
}

fn raw_link(path: &str, delimiter: Delimiter) -> Link {
    let port = vilcap_serial::open_serial("ptu", path, 9600).expect("open");
    Link::new("ptu", Box::new(port), delimiter, 0.5, 5.0)
}

#[test]
fn start_up_banner_and_homing_are_waited_out() {
    let clock = wall();
    let unit = sim(SimConfig { homing_secs: 0.3, ..SimConfig::default() }, clock.clone());
    let mut ptu = driver(&unit, clock, FlirConfig { reply_timeout_secs: 0.1, ..quick_driver() });
    configured(&mut ptu);
    let s = unit.state();
    assert!(s.ignored_while_homing >= 1, "the driver asked while the unit homed and waited: {s:?}");
    assert!(!s.homing);
    assert_eq!(ptu.positions().unwrap(), (0, 0));
}

#[test]
fn the_power_on_banner_is_on_the_line_before_the_first_command() {
    // The simulator really prints it (so the test above really waits it out).
    let unit = sim(quick_unit(), wall());
    let mut port = vilcap_serial::open_serial("ptu", unit.slave_path(), 9600).unwrap();
    let mut buf = [0u8; 64];
    let n = vilcap_api::Transport::read_available(&mut port, &mut buf, std::time::Duration::from_secs(5)).unwrap();
    assert_eq!(&buf[..n], b"Initializing...\r\n");
}

#[test]
fn configure_switches_to_terse_and_echo_off_and_reads_the_unit() {
    let clock = wall();
    let unit = sim(quick_unit(), clock.clone());
    let before = unit.state();
    assert!(before.echo && before.verbose, "power-on defaults: echo on, verbose feedback");
    let mut ptu = driver(&unit, clock, quick_driver());
    configured(&mut ptu);
    let s = unit.state();
    assert!(!s.echo && !s.verbose, "{s:?}");
    let ft = s.commands.iter().position(|c| c == "FT").expect("FT sent");
    let ed = s.commands.iter().position(|c| c == "ED").expect("ED sent");
    assert!(ft < ed && ed < s.commands.iter().position(|c| c == "PR").unwrap(), "settings before reading: {:?}", s.commands);
    assert!(ptu.info().firmware.contains("simulated D46"));
}

#[test]
fn echoed_verbose_and_terse_replies_parse_with_each_delimiter() {
    let unit = sim(SimConfig { initial_pan_pos: 120, ..quick_unit() }, wall());
    for delimiter in [Delimiter::Space, Delimiter::Cr, Delimiter::Lf] {
        let mut link = raw_link(unit.slave_path(), delimiter);
        // Power-on settings: echo on, verbose (`PP * Current Pan position is 120`).
        let verbose = link.request("PP", None).unwrap();
        assert_eq!(verbose, Reply::Done("Current Pan position is 120".into()), "{delimiter:?}");
        assert_eq!(link.request("FT", None).unwrap(), Reply::Done(String::new()));
        assert_eq!(link.request("PP", None).unwrap(), Reply::Done("120".into()), "echo on, terse, {delimiter:?}");
        assert_eq!(link.request("ED", None).unwrap(), Reply::Done(String::new()));
        assert_eq!(link.request("PP", None).unwrap(), Reply::Done("120".into()), "echo off, terse, {delimiter:?}");
        assert_eq!(link.request("EE", None).unwrap(), Reply::Done(String::new()));
        assert_eq!(link.request("FV", None).unwrap(), Reply::Done("Verbose mode".into()));
    }
}

#[test]
fn limits_and_resolution_are_read_from_the_unit() {
    let clock = wall();
    let config = SimConfig { pan_max_pos: 3091, tilt_min_pos: -903, tilt_max_pos: 601, arcsec_per_position: 92.5714, max_speed_pos_per_sec: 600, ..quick_unit() };
    let unit = sim(config, clock.clone());
    let mut ptu = driver(&unit, clock, quick_driver());
    configured(&mut ptu);
    let facts = ptu.unit_facts().unwrap().clone();
    assert_eq!((facts.pan.min_pos, facts.pan.max_pos, facts.tilt.min_pos, facts.tilt.max_pos), (-3090, 3091, -903, 601));
    assert_eq!((facts.pan.max_speed_pos_per_sec, facts.pan.base_speed_pos_per_sec, facts.pan.lower_speed_pos_per_sec), (600, Some(100), Some(0)));
    let r = Resolution { arcsec_per_position: 92.5714 };
    let hard = ptu.hard_limits();
    assert!((hard.pan.max_rad - r.rad_from_positions(3091)).abs() < 1e-12);
    assert!((hard.tilt.min_rad - r.rad_from_positions(-903)).abs() < 1e-12);
    assert!((hard.max_speed_rad_per_sec - r.rad_rate_from_positions(600.0)).abs() < 1e-12);
    assert_eq!(ptu.soft_limits(), hard, "soft limits start at the hard ones");
}

#[test]
fn unit_refusals_are_typed_errors() {
    let unit = sim(quick_unit(), wall());
    let mut link = raw_link(unit.slave_path(), Delimiter::Space);
    let res = Some(Resolution { arcsec_per_position: 185.1428 });
    let Reply::Refused(text) = link.request("PP", Some("4000")).unwrap() else { panic!("PP4000 accepted") };
    let e = refusal_error("ptu", &text, Some(4000), res);
    assert!(matches!(&e, DeviceError::Limit { quantity, max, .. } if quantity == "pan_deg" && (max - 3090.0 * 185.1428 / 3600.0).abs() < 1e-9), "{e:?}");
    let Reply::Refused(text) = link.request("TS", Some("900")).unwrap() else { panic!("TS900 accepted") };
    assert_eq!(text, "Tilt speed cannot exceed 600 pos/sec");
    assert_eq!(refusal_error("ptu", &text, Some(900), None).cause(), "limit");
    let Reply::Refused(text) = link.request("ZZ", None).unwrap() else { panic!("ZZ accepted") };
    assert_eq!(refusal_error("ptu", &text, None, None).cause(), "device-reported");
}

#[test]
fn a_unit_refusing_a_move_is_a_limit_error_and_nothing_moves() {
    let clock = wall();
    let unit = sim(quick_unit(), clock.clone());
    let mut ptu = driver(&unit, clock, quick_driver());
    active(&mut ptu);
    unit.set_refuse_positions(true);
    let e = ptu.start_move(&MoveCommand { pan_rad: 0.2, tilt_rad: 0.0, speed_rad_per_sec: 0.3, accel_rad_per_sec2: 1.0 }).unwrap_err();
    assert!(matches!(&e, DeviceError::Limit { quantity, .. } if quantity == "pan_deg"), "{e:?}");
    let s = unit.state();
    assert_eq!((s.pan_target_pos, s.moving), (0, false));
    assert_eq!(ptu.motion_status().unwrap(), MotionStatus::Idle);
}

#[test]
fn garbage_before_replies_is_skipped() {
    let clock = wall();
    let unit = sim(SimConfig { initial_pan_pos: 77, ..quick_unit() }, clock.clone());
    let mut ptu = driver(&unit, clock, quick_driver());
    unit.set_garbage_before_replies(Some("Initializing...\r\n@#$ chatter 12 *not a reply"));
    configured(&mut ptu);
    assert_eq!(ptu.positions().unwrap(), (77, 0));
}

#[test]
fn garbled_replies_are_malformed_reply_errors_naming_the_bytes_then_recover() {
    let clock = wall();
    let unit = sim(quick_unit(), clock.clone());
    let mut ptu = driver(&unit, clock, FlirConfig { reply_timeout_secs: 0.2, ..quick_driver() });
    configured(&mut ptu);
    unit.set_garble_replies(true);
    let e = ptu.positions().unwrap_err();
    assert!(matches!(&e, DeviceError::MalformedReply { reply, .. } if reply.contains("garbled")), "{e:?}");
    unit.set_garble_replies(false);
    assert_eq!(ptu.positions().unwrap(), (0, 0));
}

#[test]
fn silence_is_a_timeout_and_the_link_recovers() {
    let clock = wall();
    let unit = sim(quick_unit(), clock.clone());
    let mut ptu = driver(&unit, clock, FlirConfig { reply_timeout_secs: 0.2, ..quick_driver() });
    configured(&mut ptu);
    unit.set_silent(true);
    let e = ptu.position().unwrap_err();
    assert!(matches!(&e, DeviceError::Timeout { operation, .. } if operation.contains("PP")), "{e:?}");
    unit.set_silent(false);
    assert!(ptu.position().is_ok());
}

#[test]
fn a_late_reply_times_out_and_the_next_reply_is_the_right_one() {
    let clock = wall();
    let unit = sim(SimConfig { initial_pan_pos: 250, initial_tilt_pos: -100, ..quick_unit() }, clock.clone());
    let mut ptu = driver(&unit, clock, FlirConfig { resync_timeout_secs: 10.0, ..quick_driver() });
    configured(&mut ptu);
    ptu.set_reply_timeout_secs(0.1);
    unit.set_reply_delay_secs(1.0);
    let e = ptu.positions().unwrap_err();
    assert_eq!(e.cause(), "timeout", "{e:?}");
    unit.set_reply_delay_secs(0.0);
    // The late `* 250` lands now; it must not be taken for the next answer.
    assert_eq!(ptu.positions().unwrap(), (250, -100));
    assert_eq!(ptu.positions().unwrap(), (250, -100));
}

#[test]
fn a_baud_mismatch_is_a_timeout() {
    let clock = wall();
    let unit = sim(quick_unit(), clock.clone());
    let mut ptu = driver_at(&unit, clock.clone(), FlirConfig { reply_timeout_secs: 0.1, startup_timeout_secs: 0.5, ..quick_driver() }, 19200);
    let e = ptu.on_configure().unwrap_err();
    assert_eq!(e.cause(), "timeout", "{e:?}");
    assert!(unit.state().ignored_for_baud > 0);
    drop(ptu);
    // The unit switched rate under a configured driver.
    let mut ptu = driver(&unit, clock, FlirConfig { reply_timeout_secs: 0.2, ..quick_driver() });
    configured(&mut ptu);
    unit.set_unit_baud(115200);
    assert_eq!(ptu.positions().unwrap_err().cause(), "timeout");
}

#[test]
fn a_stalled_axis_is_a_fault_naming_it() {
    let clock = VirtualClock::new();
    let shared: Arc<dyn Clock> = Arc::new(clock.clone());
    let unit = sim(quick_unit(), shared.clone());
    let mut ptu = driver(&unit, shared, quick_driver());
    active(&mut ptu);
    unit.set_stall(Axis::Pan, true);
    ptu.start_move(&MoveCommand { pan_rad: 0.5, tilt_rad: 0.05, speed_rad_per_sec: 0.3, accel_rad_per_sec2: 1.0 }).unwrap();
    let e = ptu.wait_until_idle(60.0).unwrap_err();
    assert!(matches!(&e, DeviceError::DeviceReported { message, .. } if message.contains("pan axis") && !message.contains("tilt")), "{e:?}");
    let s = unit.state();
    assert!(s.pan_pos != s.pan_target_pos && s.tilt_pos == s.tilt_target_pos, "{s:?}");
}

#[test]
fn a_move_reaches_its_goal_in_whole_positions_at_the_commanded_speed() {
    let clock = VirtualClock::new();
    let shared: Arc<dyn Clock> = Arc::new(clock.clone());
    let unit = sim(quick_unit(), shared.clone());
    let mut ptu = driver(&unit, shared, quick_driver());
    active(&mut ptu);
    let r = Resolution { arcsec_per_position: 185.1428 };
    let cmd = MoveCommand { pan_rad: r.rad_from_positions(1000) + 0.3 * r.rad_per_position(), tilt_rad: r.rad_from_positions(-300), speed_rad_per_sec: r.rad_rate_from_positions(400.0), accel_rad_per_sec2: r.rad_rate_from_positions(2000.0) };
    ptu.start_move(&cmd).unwrap();
    assert!(matches!(ptu.motion_status().unwrap(), MotionStatus::Moving { .. }));
    let s = unit.state();
    assert_eq!((s.pan_target_pos, s.tilt_target_pos, s.pan_speed_pos_per_sec, s.pan_accel_pos_per_sec2), (1000, -300, 400, 2000));
    ptu.wait_until_idle(60.0).unwrap();
    assert_eq!(ptu.positions().unwrap(), (1000, -300));
    assert_eq!(ptu.motion_status().unwrap(), MotionStatus::Idle);
}

#[test]
fn activation_sends_no_goal_and_home_is_pp0_tp0_not_r() {
    let clock = VirtualClock::new();
    let shared: Arc<dyn Clock> = Arc::new(clock.clone());
    let unit = sim(SimConfig { initial_pan_pos: 250, initial_tilt_pos: -100, ..quick_unit() }, shared.clone());
    let mut ptu = driver(&unit, shared, quick_driver());
    active(&mut ptu);
    let sent = unit.state().commands;
    assert!(!sent.iter().any(|c| is_set(c, "PP") || is_set(c, "TP")), "activation sent a goal: {sent:?}");
    assert_eq!(ptu.positions().unwrap(), (250, -100));
    ptu.home(0.3, 1.0).unwrap();
    ptu.wait_until_idle(60.0).unwrap();
    assert_eq!(ptu.positions().unwrap(), (0, 0));
    let sent = unit.state().commands;
    assert!(sent.iter().any(|c| c == "PP0") && sent.iter().any(|c| c == "TP0"), "{sent:?}");
    assert!(!sent.iter().any(|c| c == "R"), "home recalibrated: {sent:?}");
}

#[test]
fn a_move_beyond_the_soft_limits_never_reaches_the_unit() {
    let clock = wall();
    let unit = sim(quick_unit(), clock.clone());
    let mut ptu = driver(&unit, clock, quick_driver());
    active(&mut ptu);
    let hard = ptu.hard_limits();
    let e = ptu.start_move(&MoveCommand { pan_rad: hard.pan.max_rad + 0.01, tilt_rad: 0.0, speed_rad_per_sec: 0.3, accel_rad_per_sec2: 1.0 }).unwrap_err();
    assert_eq!(e.cause(), "limit");
    assert!(!unit.state().commands.iter().any(|c| is_set(c, "PP")));
}

#[test]
fn reset_is_the_recalibration_and_waits_for_its_reply() {
    let clock = wall();
    let unit = sim(SimConfig { homing_secs: 0.2, initial_pan_pos: 300, ..SimConfig::default() }, clock.clone());
    let mut ptu = driver(&unit, clock, FlirConfig { reset_timeout_secs: 5.0, ..quick_driver() });
    active(&mut ptu);
    ptu.reset().unwrap();
    assert!(unit.state().commands.iter().any(|c| c == "R"));
    assert_eq!(ptu.positions().unwrap(), (0, 0));
}

#[test]
fn torque_follows_hold_power() {
    let clock = wall();
    let unit = sim(quick_unit(), clock.clone());
    let mut ptu = driver(&unit, clock, quick_driver());
    active(&mut ptu);
    assert!(ptu.torque_enabled().unwrap());
    ptu.set_torque(false).unwrap();
    assert!(!ptu.torque_enabled().unwrap());
    let sent = unit.state().commands;
    assert!(sent.iter().any(|c| c == "PHO") && sent.iter().any(|c| c == "THO"), "{sent:?}");
}

#[test]
fn backlash_shows_in_the_load_not_in_the_reported_position() {
    let clock = VirtualClock::new();
    let shared: Arc<dyn Clock> = Arc::new(clock.clone());
    let unit = sim(SimConfig { backlash_pos: 8, ..quick_unit() }, shared.clone());
    let mut ptu = driver(&unit, shared, quick_driver());
    active(&mut ptu);
    let r = Resolution { arcsec_per_position: 185.1428 };
    let go = |ptu: &mut FlirPtu, pos: i64| {
        ptu.start_move(&MoveCommand { pan_rad: r.rad_from_positions(pos), tilt_rad: 0.0, speed_rad_per_sec: 0.3, accel_rad_per_sec2: 1.0 }).unwrap();
        ptu.wait_until_idle(60.0).unwrap();
    };
    go(&mut ptu, 200);
    let forward = unit.state().pan_load_pos;
    go(&mut ptu, 0);
    let s = unit.state();
    assert_eq!(s.pan_pos, 0, "the unit reports its motor");
    assert_eq!(forward - s.pan_load_pos, 200 - 8, "the reversal lost the dead band");
    assert_eq!(first_integer("0"), Some(0));
}
