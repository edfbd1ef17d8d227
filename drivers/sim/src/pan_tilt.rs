//! A pan/tilt that mirrors commands to states: trapezoidal motion on the clock, soft
//! and hard limits, halt, home, torque, and switches that cut the link or stall it.

use std::sync::{Arc, Mutex, MutexGuard};
use vilcap_api::{
    trapezoid_duration_secs, trapezoid_position_rad, Clock, ClockTime, DeviceError, DeviceInfo, DeviceResult,
    Lifecycle, LifecycleState, MotionStatus, MoveCommand, PanTilt, PanTiltLimits, PanTiltPosition, PanTiltRead,
};

#[derive(Debug, Clone, Copy, PartialEq)]
struct Profile {
    from: PanTiltPosition,
    to: PanTiltPosition,
    start: ClockTime,
    speed_rad_per_sec: f64,
    accel_rad_per_sec2: f64,
}

impl Profile {
    fn duration_secs(&self) -> f64 {
        let pan = trapezoid_duration_secs(self.to.pan_rad - self.from.pan_rad, self.speed_rad_per_sec, self.accel_rad_per_sec2);
        let tilt = trapezoid_duration_secs(self.to.tilt_rad - self.from.tilt_rad, self.speed_rad_per_sec, self.accel_rad_per_sec2);
        pan.max(tilt)
    }
    fn at(&self, now: ClockTime) -> PanTiltPosition {
        let t = now.secs_since(self.start);
        PanTiltPosition {
            pan_rad: self.from.pan_rad
                + trapezoid_position_rad(self.to.pan_rad - self.from.pan_rad, self.speed_rad_per_sec, self.accel_rad_per_sec2, t),
            tilt_rad: self.from.tilt_rad
                + trapezoid_position_rad(self.to.tilt_rad - self.from.tilt_rad, self.speed_rad_per_sec, self.accel_rad_per_sec2, t),
        }
    }
    fn done(&self, now: ClockTime) -> bool {
        now.secs_since(self.start) >= self.duration_secs()
    }
}

/// Everything a test may want to know about the simulated unit.
#[derive(Debug, Clone, PartialEq)]
pub struct SimPanTiltState {
    pub lifecycle: LifecycleState,
    pub position: PanTiltPosition,
    pub moving: bool,
    pub halted: bool,
    pub torque_enabled: bool,
    pub moves_started: u64,
    pub link_cut: bool,
    pub stalled: bool,
}

#[derive(Debug)]
struct Inner {
    lifecycle: LifecycleState,
    rest: PanTiltPosition,
    profile: Option<Profile>,
    halted: bool,
    torque: bool,
    moves_started: u64,
    link_cut: bool,
    stalled: bool,
    soft: PanTiltLimits,
}

/// Shared view of a simulated pan/tilt, for the camera and for tests.
#[derive(Clone)]
pub struct SimPanTiltHandle {
    inner: Arc<Mutex<Inner>>,
    clock: Arc<dyn Clock>,
}

impl SimPanTiltHandle {
    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
    /// Where the axes are now (settles a finished profile).
    pub fn position_now(&self) -> PanTiltPosition {
        let now = self.clock.now();
        let mut s = self.lock();
        settle(&mut s, now);
        current(&s, now)
    }
    pub fn state(&self) -> SimPanTiltState {
        let now = self.clock.now();
        let mut s = self.lock();
        settle(&mut s, now);
        SimPanTiltState {
            lifecycle: s.lifecycle,
            position: current(&s, now),
            moving: s.profile.is_some(),
            halted: s.halted,
            torque_enabled: s.torque,
            moves_started: s.moves_started,
            link_cut: s.link_cut,
            stalled: s.stalled,
        }
    }
    /// Cut or restore the link: while cut every call fails as a transport error.
    pub fn cut_link(&self, cut: bool) {
        self.lock().link_cut = cut;
    }
    /// Make the unit stall: moves start but never finish, and status reports a fault.
    pub fn stall(&self, stalled: bool) {
        self.lock().stalled = stalled;
    }
}

fn current(s: &Inner, now: ClockTime) -> PanTiltPosition {
    match (&s.profile, s.stalled) {
        (Some(_), true) => s.rest,
        (Some(p), false) => p.at(now),
        (None, _) => s.rest,
    }
}

fn settle(s: &mut Inner, now: ClockTime) {
    if let Some(p) = s.profile {
        if !s.stalled && p.done(now) {
            s.rest = p.to;
            s.profile = None;
        }
    }
}

pub struct SimPanTilt {
    name: String,
    hard: PanTiltLimits,
    handle: SimPanTiltHandle,
}

impl SimPanTilt {
    pub fn new(name: &str, hard: PanTiltLimits, initial: PanTiltPosition, clock: Arc<dyn Clock>) -> Self {
        let inner = Inner {
            lifecycle: LifecycleState::Unconfigured,
            rest: initial,
            profile: None,
            halted: false,
            torque: false,
            moves_started: 0,
            link_cut: false,
            stalled: false,
            soft: hard,
        };
        SimPanTilt { name: name.to_string(), hard, handle: SimPanTiltHandle { inner: Arc::new(Mutex::new(inner)), clock } }
    }

    pub fn handle(&self) -> SimPanTiltHandle {
        self.handle.clone()
    }

    fn link(&self) -> DeviceResult<MutexGuard<'_, Inner>> {
        let s = self.handle.lock();
        if s.link_cut {
            return Err(DeviceError::Transport { device: self.name.clone(), message: "simulated link cut".into() });
        }
        Ok(s)
    }

    /// Freeze a running move where the axes are now (a halt).
    fn stop_where_it_is(&mut self) -> DeviceResult<()> {
        let now = self.handle.clock.now();
        let mut s = self.link()?;
        settle(&mut s, now);
        if s.profile.is_some() {
            s.rest = current(&s, now);
            s.profile = None;
            s.halted = true;
        }
        Ok(())
    }

    fn begin(&mut self, to: PanTiltPosition, speed: f64, accel: f64) -> DeviceResult<()> {
        let now = self.handle.clock.now();
        let mut s = self.link()?;
        if s.lifecycle != LifecycleState::Active {
            return Err(DeviceError::WrongState { device: self.name.clone(), operation: "move".into(), state: s.lifecycle.to_string() });
        }
        settle(&mut s, now);
        let from = current(&s, now);
        s.rest = from;
        s.profile = Some(Profile { from, to, start: now, speed_rad_per_sec: speed, accel_rad_per_sec2: accel });
        s.halted = false;
        s.torque = true;
        s.moves_started += 1;
        Ok(())
    }
}

impl Lifecycle for SimPanTilt {
    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            name: self.name.clone(),
            driver: "sim".into(),
            model: "plain simulated pan/tilt".into(),
            serial: format!("SIM-PT-{}", self.name),
            firmware: env!("CARGO_PKG_VERSION").into(),
        }
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        let mut s = self.link()?;
        s.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        let now = self.handle.clock.now();
        let mut s = self.link()?;
        // Hold the current readback as the command: activation never moves the unit.
        settle(&mut s, now);
        s.rest = current(&s, now);
        s.profile = None;
        s.torque = true;
        s.lifecycle = LifecycleState::Active;
        Ok(())
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        // An inactive unit does not move: a move still running is halted.
        self.stop_where_it_is()?;
        self.link()?.lifecycle = LifecycleState::Inactive;
        Ok(())
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        let mut s = self.link()?;
        s.lifecycle = LifecycleState::Finalized;
        Ok(())
    }
}

impl PanTiltRead for SimPanTilt {
    fn position(&self) -> DeviceResult<PanTiltPosition> {
        let now = self.handle.clock.now();
        let mut s = self.link()?;
        settle(&mut s, now);
        Ok(current(&s, now))
    }
    fn motion_status(&self) -> DeviceResult<MotionStatus> {
        let now = self.handle.clock.now();
        let mut s = self.link()?;
        settle(&mut s, now);
        Ok(match (&s.profile, s.stalled, s.halted) {
            (Some(_), true, _) => MotionStatus::Fault { message: "simulated stall".into() },
            (Some(p), false, _) => {
                let d = p.duration_secs();
                MotionStatus::Moving { progress: if d > 0.0 { (now.secs_since(p.start) / d).min(1.0) } else { 1.0 } }
            }
            (None, _, true) => MotionStatus::Halted,
            (None, _, false) => MotionStatus::Idle,
        })
    }
    fn hard_limits(&self) -> PanTiltLimits {
        self.hard
    }
    fn soft_limits(&self) -> PanTiltLimits {
        self.handle.lock().soft
    }
    fn torque_enabled(&self) -> DeviceResult<bool> {
        Ok(self.link()?.torque)
    }
}

impl PanTilt for SimPanTilt {
    fn start_move(&mut self, cmd: &MoveCommand) -> DeviceResult<()> {
        self.soft_limits().check(&self.name, cmd)?;
        self.begin(PanTiltPosition { pan_rad: cmd.pan_rad, tilt_rad: cmd.tilt_rad }, cmd.speed_rad_per_sec, cmd.accel_rad_per_sec2)
    }
    fn halt(&mut self) -> DeviceResult<()> {
        self.stop_where_it_is()
    }
    fn home(&mut self, speed_rad_per_sec: f64, accel_rad_per_sec2: f64) -> DeviceResult<()> {
        self.begin(PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, speed_rad_per_sec, accel_rad_per_sec2)
    }
    fn set_soft_limits(&mut self, limits: PanTiltLimits) -> DeviceResult<()> {
        if !(self.hard.pan.encloses(&limits.pan) && self.hard.tilt.encloses(&limits.tilt))
            || limits.max_speed_rad_per_sec > self.hard.max_speed_rad_per_sec
            || limits.max_accel_rad_per_sec2 > self.hard.max_accel_rad_per_sec2
        {
            return Err(DeviceError::Limit {
                device: self.name.clone(),
                quantity: "soft limits".into(),
                requested: limits.pan.max_rad.to_degrees(),
                min: self.hard.pan.min_rad.to_degrees(),
                max: self.hard.pan.max_rad.to_degrees(),
            });
        }
        self.link()?.soft = limits;
        Ok(())
    }
    fn set_torque(&mut self, enabled: bool) -> DeviceResult<()> {
        self.link()?.torque = enabled;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_api::{AxisLimits, Unconfigured, VirtualClock};

    fn limits() -> PanTiltLimits {
        PanTiltLimits {
            pan: AxisLimits { min_rad: -2.0, max_rad: 2.0 },
            tilt: AxisLimits { min_rad: -0.5, max_rad: 0.5 },
            max_speed_rad_per_sec: 1.0,
            max_accel_rad_per_sec2: 2.0,
        }
    }

    #[test]
    fn a_move_takes_the_trapezoid_time_and_ends_at_its_goal() {
        let clock = VirtualClock::new();
        let pt = SimPanTilt::new("pt", limits(), PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, Arc::new(clock.clone()));
        let handle = pt.handle();
        let mut active = Unconfigured::new(pt).configure().unwrap().activate().unwrap();
        let cmd = MoveCommand { pan_rad: 1.0, tilt_rad: 0.2, speed_rad_per_sec: 0.5, accel_rad_per_sec2: 1.0 };
        active.start_move(&cmd).unwrap();
        assert!(matches!(active.motion_status().unwrap(), MotionStatus::Moving { .. }));
        clock.sleep_secs(2.5);
        assert_eq!(active.motion_status().unwrap(), MotionStatus::Idle);
        assert_eq!(handle.state().position, PanTiltPosition { pan_rad: 1.0, tilt_rad: 0.2 });
    }

    #[test]
    fn activation_holds_the_current_position() {
        let clock = VirtualClock::new();
        let start = PanTiltPosition { pan_rad: 0.3, tilt_rad: -0.1 };
        let pt = SimPanTilt::new("pt", limits(), start, Arc::new(clock.clone()));
        let handle = pt.handle();
        let _active = Unconfigured::new(pt).configure().unwrap().activate().unwrap();
        clock.sleep_secs(10.0);
        let s = handle.state();
        assert_eq!((s.position, s.moving, s.moves_started), (start, false, 0));
    }

    #[test]
    fn moves_beyond_soft_limits_are_refused_as_limit_errors() {
        let clock = VirtualClock::new();
        let pt = SimPanTilt::new("pt", limits(), PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, Arc::new(clock));
        let mut active = Unconfigured::new(pt).configure().unwrap().activate().unwrap();
        let err = active.start_move(&MoveCommand { pan_rad: 3.0, tilt_rad: 0.0, speed_rad_per_sec: 0.5, accel_rad_per_sec2: 1.0 });
        assert_eq!(err.unwrap_err().cause(), "limit");
    }

    #[test]
    fn halt_freezes_mid_move_and_a_cut_link_is_a_transport_error() {
        let clock = VirtualClock::new();
        let pt = SimPanTilt::new("pt", limits(), PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, Arc::new(clock.clone()));
        let handle = pt.handle();
        let mut active = Unconfigured::new(pt).configure().unwrap().activate().unwrap();
        active.start_move(&MoveCommand { pan_rad: 1.0, tilt_rad: 0.0, speed_rad_per_sec: 0.5, accel_rad_per_sec2: 1.0 }).unwrap();
        clock.sleep_secs(1.0);
        active.halt().unwrap();
        let at_halt = handle.state().position;
        clock.sleep_secs(5.0);
        assert_eq!(handle.state().position, at_halt);
        assert!(at_halt.pan_rad > 0.0 && at_halt.pan_rad < 1.0);
        assert_eq!(active.motion_status().unwrap(), MotionStatus::Halted);
        handle.cut_link(true);
        assert!(active.position().unwrap_err().is_link_loss());
    }

    #[test]
    fn a_failed_configure_gives_the_device_back_unconfigured() {
        let clock = VirtualClock::new();
        let pt = SimPanTilt::new("pt", limits(), PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, Arc::new(clock));
        let handle = pt.handle();
        handle.cut_link(true);
        let failed = Unconfigured::new(pt).configure().unwrap_err();
        assert_eq!(failed.error.cause(), "transport");
        handle.cut_link(false);
        assert!(failed.device.configure().is_ok());
    }
}

impl std::fmt::Debug for SimPanTilt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimPanTilt").field("name", &self.name).field("state", &self.handle.state()).finish()
    }
}

#[cfg(test)]
mod compliance {
    use super::*;
    use vilcap_api::compliance::PanTiltSuite;
    use vilcap_api::{AxisLimits, VirtualClock};

    #[test]
    fn the_plain_simulator_passes_the_pan_tilt_compliance_suite() {
        let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
        let limits = PanTiltLimits {
            pan: AxisLimits { min_rad: -2.5, max_rad: 2.5 },
            tilt: AxisLimits { min_rad: -0.8, max_rad: 0.5 },
            max_speed_rad_per_sec: 1.0,
            max_accel_rad_per_sec2: 2.0,
        };
        let pt = SimPanTilt::new("pt", limits, PanTiltPosition { pan_rad: 0.1, tilt_rad: 0.0 }, clock.clone());
        PanTiltSuite { clock, tolerance_rad: 1e-9, move_bound_secs: 30.0 }.run(Box::new(pt)).unwrap();
    }
}
