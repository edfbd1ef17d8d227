//! One simulated axis in whole positions: a trapezoid on the injected clock (positions
//! are computed from `clock.now()`, nothing sleeps), a stall that stops a move half
//! way, and backlash: the load follows the motor inside a dead band, so the first
//! `backlash_pos` of travel after a change of direction do not move it.

use vilcap_api::{trapezoid_duration_secs, trapezoid_position_rad, ClockTime};

#[derive(Debug, Clone, Copy)]
struct Move {
    from: i64,
    to: i64,
    start: ClockTime,
    speed: f64,
    accel: f64,
    /// Where a stalled axis stops (between `from` and `to`).
    stop_at: Option<i64>,
}

impl Move {
    fn done(&self, now: ClockTime) -> bool {
        now.secs_since(self.start) >= trapezoid_duration_secs((self.to - self.from) as f64, self.speed, self.accel)
    }
    fn at(&self, now: ClockTime) -> i64 {
        let t = now.secs_since(self.start);
        let p = self.from + trapezoid_position_rad((self.to - self.from) as f64, self.speed, self.accel, t).round() as i64;
        match self.stop_at {
            Some(s) if self.to >= self.from => p.min(s),
            Some(s) => p.max(s),
            None => p,
        }
    }
}

#[derive(Debug, Clone)]
pub struct AxisSim {
    rest: i64,
    active: Option<Move>,
    /// The last commanded goal (a stalled axis never gets there).
    goal: i64,
    /// The load (what a camera would see) as opposed to the motor (what is reported).
    load: i64,
    backlash_pos: i64,
    pub speed_pos_per_sec: i64,
    pub accel_pos_per_sec2: i64,
    /// Moves begun while set stop half way.
    pub stall: bool,
}

impl AxisSim {
    pub fn new(position: i64, backlash_pos: i64, speed_pos_per_sec: i64, accel_pos_per_sec2: i64) -> Self {
        // As if the last move was forward: the load trails the motor by the dead band.
        AxisSim { rest: position, active: None, goal: position, load: position - backlash_pos, backlash_pos, speed_pos_per_sec, accel_pos_per_sec2, stall: false }
    }

    /// The motor position (what `PP`/`TP` report).
    pub fn position(&self, now: ClockTime) -> i64 {
        self.active.map_or(self.rest, |m| m.at(now))
    }

    pub fn target(&self) -> i64 {
        self.goal
    }

    pub fn moving(&self, now: ClockTime) -> bool {
        self.active.is_some_and(|m| !m.done(now))
    }

    pub fn load_position(&self) -> i64 {
        self.load
    }

    /// Finish a move whose time is up and let the load follow the motor. Called before
    /// every command and read; within one move the motor is monotonic, so sampling
    /// there loses nothing.
    pub fn settle(&mut self, now: ClockTime) {
        let motor = self.position(now);
        if self.active.is_some_and(|m| m.done(now)) {
            self.rest = motor;
            self.active = None;
        }
        if self.load < motor - self.backlash_pos {
            self.load = motor - self.backlash_pos;
        } else if self.load > motor {
            self.load = motor;
        }
    }

    pub fn go(&mut self, to: i64, now: ClockTime) {
        self.settle(now);
        let from = self.position(now);
        let stop_at = self.stall.then_some(from + (to - from) / 2);
        self.rest = from;
        self.goal = to;
        self.active = Some(Move { from, to, start: now, speed: self.speed_pos_per_sec as f64, accel: self.accel_pos_per_sec2 as f64, stop_at });
    }

    /// Stop where the axis is (the simulated unit stops at once).
    pub fn halt(&mut self, now: ClockTime) {
        self.settle(now);
        self.rest = self.position(now);
        self.goal = self.rest;
        self.active = None;
    }

    /// Where a reset leaves the axis.
    pub fn place(&mut self, position: i64) {
        self.rest = position;
        self.goal = position;
        self.active = None;
        self.load = position - self.backlash_pos;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_move_follows_the_trapezoid_and_ends_on_its_goal() {
        let mut a = AxisSim::new(0, 0, 100, 1000);
        a.go(1000, ClockTime::ZERO);
        let half = trapezoid_duration_secs(1000.0, 100.0, 1000.0) / 2.0;
        assert_eq!(a.position(ClockTime::from_secs_f64(half)), 500);
        assert!(a.moving(ClockTime::from_secs_f64(half)));
        a.settle(ClockTime::from_secs_f64(20.0));
        assert_eq!((a.position(ClockTime::from_secs_f64(20.0)), a.moving(ClockTime::from_secs_f64(20.0))), (1000, false));
    }

    #[test]
    fn backlash_swallows_the_first_travel_after_a_reversal() {
        let mut a = AxisSim::new(0, 10, 1000, 10000);
        let t = |s: f64| ClockTime::from_secs_f64(s);
        let load0 = a.load_position();
        a.go(100, t(0.0));
        a.settle(t(5.0));
        assert_eq!(a.load_position() - load0, 100, "no reversal: the load moves with the motor");
        let forward = a.load_position();
        a.go(0, t(5.0));
        a.settle(t(10.0));
        assert_eq!(a.position(t(10.0)), 0, "the motor is back where it started");
        assert_eq!(forward - a.load_position(), 90, "reversal: 100 of motor travel moved the load 100 - backlash");
    }

    #[test]
    fn a_stalled_axis_stops_half_way() {
        let mut a = AxisSim::new(0, 0, 1000, 10000);
        a.stall = true;
        a.go(600, ClockTime::ZERO);
        a.settle(ClockTime::from_secs_f64(10.0));
        assert_eq!(a.position(ClockTime::from_secs_f64(10.0)), 300);
    }
}
