//! `FlirPtu`: the FLIR / Directed Perception PTU as a vilcap pan/tilt.
//!
//! Activation holds the current position by not moving: it sends `H` (a no-op at
//! rest, and it stops a move left running by an earlier session) and takes the
//! present positions as the goal; it never sends `PP`/`TP`. Completion is judged by
//! polling `PP`/`TP` and comparing whole positions with the goal (never floats; `A`
//! is not used, because its reply would wait out the whole move inside one reply
//! timeout). A move still short of its goal at twice its trapezoid time plus a grace
//! period is reported as a fault naming the axis (a stall). Home is `PP0 TP0`; `R`
//! (a ~30 s recalibration sweep) is the separate [`FlirPtu::reset`].

use crate::config::FlirConfig;
use crate::configure::{configure, expect_done, query_integer};
use crate::link::Link;
use crate::reply::{refusal_error, Reply};
use crate::unit::{Axis, UnitFacts};
use std::sync::{Arc, Mutex, MutexGuard};
use vilcap_api::{
    trapezoid_duration_secs, AxisLimits, Clock, ClockTime, DeviceError, DeviceInfo, DeviceResult, Lifecycle, MotionStatus,
    MoveCommand, PanTilt, PanTiltLimits, PanTiltPosition, PanTiltRead, Transport,
};

/// The move in progress, in positions.
#[derive(Debug, Clone, Copy)]
struct Goal {
    from: (i64, i64),
    to: (i64, i64),
    started: ClockTime,
    expected_secs: f64,
}

pub struct FlirPtu {
    name: String,
    clock: Arc<dyn Clock>,
    config: FlirConfig,
    link: Mutex<Link>,
    facts: Option<UnitFacts>,
    hard: PanTiltLimits,
    soft: PanTiltLimits,
    goal: Option<Goal>,
    halted: bool,
    active: bool,
}

const EMPTY_LIMITS: PanTiltLimits = PanTiltLimits {
    pan: AxisLimits { min_rad: 0.0, max_rad: 0.0 },
    tilt: AxisLimits { min_rad: 0.0, max_rad: 0.0 },
    max_speed_rad_per_sec: 0.0,
    max_accel_rad_per_sec2: 0.0,
};

impl FlirPtu {
    pub fn new(name: &str, transport: Box<dyn Transport>, clock: Arc<dyn Clock>, config: FlirConfig) -> Self {
        let link = Link::new(name, transport, config.delimiter, config.reply_timeout_secs, config.resync_timeout_secs);
        FlirPtu {
            name: name.to_string(),
            clock,
            config,
            link: Mutex::new(link),
            facts: None,
            hard: EMPTY_LIMITS,
            soft: EMPTY_LIMITS,
            goal: None,
            halted: false,
            active: false,
        }
    }

    fn link(&self) -> MutexGuard<'_, Link> {
        // A panic elsewhere leaves the link as it was; the next request resyncs if needed.
        self.link.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn facts(&self, operation: &str) -> DeviceResult<&UnitFacts> {
        self.facts.as_ref().ok_or_else(|| DeviceError::WrongState { device: self.name.clone(), operation: operation.into(), state: "unconfigured".into() })
    }

    /// What configuration read from the unit (resolution, limits, speeds, version).
    pub fn unit_facts(&self) -> Option<&UnitFacts> {
        self.facts.as_ref()
    }

    /// Change the per-reply real-time bound (e.g. a slower link).
    pub fn set_reply_timeout_secs(&self, secs: f64) {
        self.link().reply_timeout_secs = secs;
    }

    /// Present positions (`PP`, `TP`), in the unit's steps.
    pub fn positions(&self) -> DeviceResult<(i64, i64)> {
        let mut link = self.link();
        Ok((query_integer(&self.name, &mut link, "PP")?, query_integer(&self.name, &mut link, "TP")?))
    }

    /// A set command; a `!` reply becomes a typed error about `value`.
    fn set(&self, command: &str, value: i64, axis: Axis) -> DeviceResult<()> {
        let resolution = self.facts.as_ref().map(|f| if axis == Axis::Pan { f.pan.resolution } else { f.tilt.resolution });
        match self.link().request(command, Some(&value.to_string()))? {
            Reply::Done(_) => Ok(()),
            Reply::Refused(text) => Err(refusal_error(&self.name, &text, Some(value), resolution)),
        }
    }

    fn require_active(&self, operation: &str) -> DeviceResult<()> {
        if self.active {
            Ok(())
        } else {
            Err(DeviceError::WrongState { device: self.name.clone(), operation: operation.into(), state: "inactive".into() })
        }
    }

    /// Recalibrate (`R`): the unit sweeps to its stops and back, ~30 s. Not home.
    pub fn reset(&mut self) -> DeviceResult<()> {
        self.require_active("reset")?;
        let bound = self.config.reset_timeout_secs;
        // The reply is like `!T!T!P!P*`: the `!` marks are progress, not errors.
        match self.link().request_within("R", None, bound)? {
            Reply::Done(_) => {}
            Reply::Refused(text) if text.ends_with('*') => {}
            Reply::Refused(text) => return Err(refusal_error(&self.name, &text, None, None)),
        }
        self.goal = None;
        self.halted = false;
        Ok(())
    }

    /// Poll until the move is done, on the driver's clock, at most `bound_secs`; a
    /// stall or a goal not reached in time is an error naming the axis.
    pub fn wait_until_idle(&self, bound_secs: f64) -> DeviceResult<()> {
        let start = self.clock.now();
        loop {
            match self.motion_status()? {
                MotionStatus::Idle | MotionStatus::Halted => return Ok(()),
                MotionStatus::Fault { message } => return Err(DeviceError::DeviceReported { device: self.name.clone(), code: 0, message }),
                MotionStatus::Moving { .. } => {}
            }
            if self.clock.now().secs_since(start) > bound_secs {
                let (pan, tilt) = self.positions()?;
                let to = self.goal.map(|g| g.to).unwrap_or((pan, tilt));
                let axis = if pan != to.0 { "pan" } else { "tilt" };
                return Err(DeviceError::Timeout {
                    device: self.name.clone(),
                    operation: format!("the {axis} axis to reach its goal (pan {pan}/{}, tilt {tilt}/{})", to.0, to.1),
                    after_secs: bound_secs,
                });
            }
            self.clock.sleep_secs(0.02);
        }
    }

    /// Send speeds, accelerations and goals for both axes; the goals last.
    fn begin(&mut self, pan_rad: f64, tilt_rad: f64, speed_rad_per_sec: f64, accel_rad_per_sec2: f64) -> DeviceResult<()> {
        self.require_active("move")?;
        let f = self.facts("move")?.clone();
        let to = (f.pan.resolution.positions_from_rad(pan_rad), f.tilt.resolution.positions_from_rad(tilt_rad));
        // Rounding to a whole step may cross a limit the radians did not.
        for (axis, pos, facts) in [(Axis::Pan, to.0, &f.pan), (Axis::Tilt, to.1, &f.tilt)] {
            if pos < facts.min_pos || pos > facts.max_pos {
                return Err(DeviceError::Limit {
                    device: self.name.clone(),
                    quantity: format!("{}_positions", axis.name()),
                    requested: pos as f64,
                    min: facts.min_pos as f64,
                    max: facts.max_pos as f64,
                });
            }
        }
        let from = self.positions()?;
        let mut expected_secs: f64 = 0.0;
        for (axis, facts, from_pos, to_pos) in [(Axis::Pan, &f.pan, from.0, to.0), (Axis::Tilt, &f.tilt, from.1, to.1)] {
            let speed = facts.resolution.positions_rate_from_rad(speed_rad_per_sec).min(facts.max_speed_pos_per_sec);
            let accel = facts.resolution.positions_rate_from_rad(accel_rad_per_sec2).min(self.config.max_accel_pos_per_sec2);
            self.set(&axis.command("S"), speed, axis)?;
            self.set(&axis.command("A"), accel, axis)?;
            expected_secs = expected_secs.max(trapezoid_duration_secs((to_pos - from_pos) as f64, speed as f64, accel as f64));
        }
        self.set("PP", to.0, Axis::Pan)?;
        if let Err(e) = self.set("TP", to.1, Axis::Tilt) {
            // Never leave half a move running: pan was accepted, so stop it.
            let _ = self.link().request("H", None);
            self.goal = None;
            return Err(e);
        }
        self.goal = Some(Goal { from, to, started: self.clock.now(), expected_secs });
        self.halted = false;
        Ok(())
    }
}

fn limits_from(f: &UnitFacts, max_accel_pos_per_sec2: i64) -> PanTiltLimits {
    let axis = |a: &crate::unit::AxisFacts| AxisLimits { min_rad: a.resolution.rad_from_positions(a.min_pos), max_rad: a.resolution.rad_from_positions(a.max_pos) };
    // One speed for both axes at this interface: the slower axis decides.
    let speed = |a: &crate::unit::AxisFacts| a.resolution.rad_rate_from_positions(a.max_speed_pos_per_sec as f64);
    let accel = |a: &crate::unit::AxisFacts| a.resolution.rad_rate_from_positions(max_accel_pos_per_sec2 as f64);
    PanTiltLimits {
        pan: axis(&f.pan),
        tilt: axis(&f.tilt),
        max_speed_rad_per_sec: speed(&f.pan).min(speed(&f.tilt)),
        max_accel_rad_per_sec2: accel(&f.pan).min(accel(&f.tilt)),
    }
}

impl Lifecycle for FlirPtu {
    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            name: self.name.clone(),
            driver: "flir-ptu-ascii".into(),
            model: "FLIR / Directed Perception PTU".into(),
            // The ASCII protocol has no serial-number query.
            serial: String::new(),
            firmware: self.facts.as_ref().map(|f| f.version.clone()).unwrap_or_else(|| "unknown (not configured)".into()),
        }
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        let facts = configure(&self.name, &mut self.link(), self.config.startup_timeout_secs)?;
        self.hard = limits_from(&facts, self.config.max_accel_pos_per_sec2);
        self.soft = self.hard;
        self.facts = Some(facts);
        Ok(())
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        expect_done(&self.name, &mut self.link(), "H", None)?;
        self.positions()?;
        self.goal = None;
        self.halted = false;
        self.active = true;
        Ok(())
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        expect_done(&self.name, &mut self.link(), "H", None)?;
        self.goal = None;
        self.active = false;
        Ok(())
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        self.link().release();
        Ok(())
    }
}

impl PanTiltRead for FlirPtu {
    fn position(&self) -> DeviceResult<PanTiltPosition> {
        let f = self.facts("position")?;
        let (pan, tilt) = self.positions()?;
        Ok(PanTiltPosition { pan_rad: f.pan.resolution.rad_from_positions(pan), tilt_rad: f.tilt.resolution.rad_from_positions(tilt) })
    }
    fn motion_status(&self) -> DeviceResult<MotionStatus> {
        let now = (self.positions()?, self.clock.now());
        let Some(goal) = self.goal else {
            return Ok(if self.halted { MotionStatus::Halted } else { MotionStatus::Idle });
        };
        let ((pan, tilt), t) = now;
        if (pan, tilt) == goal.to {
            return Ok(MotionStatus::Idle);
        }
        if t.secs_since(goal.started) > 2.0 * goal.expected_secs + self.config.stall_grace_secs {
            let short: Vec<String> = [("pan", pan, goal.to.0), ("tilt", tilt, goal.to.1)]
                .iter()
                .filter(|(_, at, to)| at != to)
                .map(|(axis, at, to)| format!("{axis} axis stopped at {at}, goal {to} (stalled)"))
                .collect();
            return Ok(MotionStatus::Fault { message: short.join("; ") });
        }
        // Progress of the axis with the most left to go, in whole positions.
        let left = |at: i64, from: i64, to: i64| if from == to { 0.0 } else { (to - at).abs() as f64 / (to - from).abs() as f64 };
        let remaining = left(pan, goal.from.0, goal.to.0).max(left(tilt, goal.from.1, goal.to.1));
        Ok(MotionStatus::Moving { progress: (1.0 - remaining).clamp(0.0, 1.0) })
    }
    fn hard_limits(&self) -> PanTiltLimits {
        self.hard
    }
    fn soft_limits(&self) -> PanTiltLimits {
        self.soft
    }
    fn torque_enabled(&self) -> DeviceResult<bool> {
        // Hold power: `PH` answers R(egular), L(ow) or O(ff), tersely or in words.
        let text = expect_done(&self.name, &mut self.link(), "PH", None)?;
        let word = text.split_whitespace().last().unwrap_or("").to_ascii_uppercase();
        Ok(!(word == "O" || word == "OFF"))
    }
}

impl PanTilt for FlirPtu {
    fn start_move(&mut self, cmd: &MoveCommand) -> DeviceResult<()> {
        self.soft.check(&self.name, cmd)?;
        self.begin(cmd.pan_rad, cmd.tilt_rad, cmd.speed_rad_per_sec, cmd.accel_rad_per_sec2)
    }
    fn halt(&mut self) -> DeviceResult<()> {
        expect_done(&self.name, &mut self.link(), "H", None)?;
        self.goal = None;
        self.halted = true;
        Ok(())
    }
    fn home(&mut self, speed_rad_per_sec: f64, accel_rad_per_sec2: f64) -> DeviceResult<()> {
        self.start_move(&MoveCommand { pan_rad: 0.0, tilt_rad: 0.0, speed_rad_per_sec, accel_rad_per_sec2 })
    }
    fn set_soft_limits(&mut self, limits: PanTiltLimits) -> DeviceResult<()> {
        let hard = self.hard;
        if !(hard.pan.encloses(&limits.pan) && hard.tilt.encloses(&limits.tilt))
            || limits.max_speed_rad_per_sec > hard.max_speed_rad_per_sec
            || limits.max_accel_rad_per_sec2 > hard.max_accel_rad_per_sec2
        {
            return Err(DeviceError::Limit {
                device: self.name.clone(),
                quantity: "soft_limits_pan_max_deg".into(),
                requested: limits.pan.max_rad.to_degrees(),
                min: hard.pan.min_rad.to_degrees(),
                max: hard.pan.max_rad.to_degrees(),
            });
        }
        self.soft = limits;
        Ok(())
    }
    fn set_torque(&mut self, enabled: bool) -> DeviceResult<()> {
        let mode = if enabled { "R" } else { "O" };
        let mut link = self.link();
        for command in ["PH", "TH"] {
            expect_done(&self.name, &mut link, command, Some(mode))?;
        }
        Ok(())
    }
}
