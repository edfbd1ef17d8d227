//! The simulated unit's command interpreter: one command token in, the reply body out
//! (without echo or line end; the server adds those). Wording follows devices.md;
//! verbose feedback (the power-on default) spells values out, terse gives `* <value>`.

use super::axis::AxisSim;
use super::SimConfig;
use crate::unit::Axis;
use vilcap_api::ClockTime;

/// Commands the unit knows, longest first so `HP` is not read as `H` + `P`.
const COMMANDS: &[&str] = &[
    "PP", "TP", "PO", "TO", "PS", "TS", "PA", "TA", "PU", "TU", "PL", "TL", "PB", "TB", "PR", "TR", "PN", "PX", "TN", "TX",
    "PH", "TH", "FT", "FV", "EE", "ED", "CI", "CV", "HP", "HT", "BT", "H", "I", "S", "R", "V", "A", "O",
];

/// `PP1200` → (`PP`, `1200`); unknown → None.
pub fn split_command(token: &str) -> Option<(&'static str, &str)> {
    let upper = token.to_ascii_uppercase();
    COMMANDS.iter().filter(|c| upper.starts_with(**c)).max_by_key(|c| c.len()).map(|c| (*c, &token[c.len()..]))
}

/// Something the server must send later, when the clock says so.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Deferred {
    /// `A`: `*` once both axes are at rest.
    Await,
    /// `R`: the recalibration reply once the sweep's time is up.
    Reset,
}

pub struct UnitSim {
    pub cfg: SimConfig,
    pub pan: AxisSim,
    pub tilt: AxisSim,
    pub echo: bool,
    pub verbose: bool,
    /// Commands get no answer until then (power-on or reset homing).
    pub homing_until: ClockTime,
    /// Hold power per axis: R, L or O.
    pub hold: [char; 2],
    /// Position sets are refused as if beyond the limit (a fault).
    pub refuse_positions: bool,
}

pub enum Outcome {
    Reply(String),
    Later(Deferred),
}

impl UnitSim {
    pub fn new(cfg: SimConfig, now: ClockTime) -> Self {
        let axis = |p: i64| AxisSim::new(p, cfg.backlash_pos, cfg.default_speed_pos_per_sec, cfg.default_accel_pos_per_sec2);
        UnitSim {
            pan: axis(cfg.initial_pan_pos),
            tilt: axis(cfg.initial_tilt_pos),
            echo: true,
            verbose: true,
            homing_until: now.plus_secs(cfg.homing_secs),
            hold: ['R', 'R'],
            refuse_positions: false,
            cfg,
        }
    }

    pub fn axis(&mut self, axis: Axis) -> &mut AxisSim {
        match axis {
            Axis::Pan => &mut self.pan,
            Axis::Tilt => &mut self.tilt,
        }
    }

    pub fn settle(&mut self, now: ClockTime) {
        self.pan.settle(now);
        self.tilt.settle(now);
    }

    pub fn at_rest(&mut self, now: ClockTime) -> bool {
        self.settle(now);
        !self.pan.moving(now) && !self.tilt.moving(now)
    }

    fn limits(&self, axis: Axis) -> (i64, i64) {
        match axis {
            Axis::Pan => (self.cfg.pan_min_pos, self.cfg.pan_max_pos),
            Axis::Tilt => (self.cfg.tilt_min_pos, self.cfg.tilt_max_pos),
        }
    }

    /// `* <value>` tersely, `* <words>` verbosely.
    fn value(&self, terse: impl ToString, words: String) -> String {
        if self.verbose {
            format!("* {words}")
        } else {
            format!("* {}", terse.to_string())
        }
    }

    pub fn execute(&mut self, token: &str, now: ClockTime) -> Outcome {
        self.settle(now);
        let Some((cmd, arg)) = split_command(token) else { return Outcome::Reply("! Illegal Command".into()) };
        let axis = if cmd.starts_with('T') { Axis::Tilt } else { Axis::Pan };
        let word = if axis == Axis::Tilt { "Tilt" } else { "Pan" };
        let number = arg.parse::<i64>();
        let reply = |s: &str| Outcome::Reply(s.to_string());
        match (cmd, arg.is_empty()) {
            ("PP" | "TP", true) => {
                let p = self.axis(axis).position(now);
                Outcome::Reply(self.value(p, format!("Current {word} position is {p}")))
            }
            ("PP" | "TP" | "PO" | "TO", false) => {
                let Ok(v) = number else { return reply("! Illegal argument") };
                let to = if cmd.ends_with('O') { self.axis(axis).position(now) + v } else { v };
                let (min, max) = self.limits(axis);
                if to > max || self.refuse_positions {
                    return Outcome::Reply(format!("! Maximum allowable {word} position is {max}"));
                }
                if to < min {
                    return Outcome::Reply(format!("! Minimum allowable {word} position is {min}"));
                }
                self.axis(axis).go(to, now);
                reply("*")
            }
            ("PS" | "TS", true) => {
                let v = self.axis(axis).speed_pos_per_sec;
                Outcome::Reply(self.value(v, format!("Target {word} speed is {v} positions/sec")))
            }
            ("PS" | "TS", false) => {
                let Ok(v) = number else { return reply("! Illegal argument") };
                if v > self.cfg.max_speed_pos_per_sec {
                    return Outcome::Reply(format!("! {word} speed cannot exceed {} pos/sec", self.cfg.max_speed_pos_per_sec));
                }
                if v < self.cfg.lower_speed_pos_per_sec.max(1) {
                    return Outcome::Reply(format!("! {word} speed must be at least {} pos/sec", self.cfg.lower_speed_pos_per_sec.max(1)));
                }
                self.axis(axis).speed_pos_per_sec = v;
                reply("*")
            }
            ("PA" | "TA", true) => {
                let v = self.axis(axis).accel_pos_per_sec2;
                Outcome::Reply(self.value(v, format!("{word} acceleration is {v} positions/sec^2")))
            }
            ("PA" | "TA", false) => match number {
                Ok(v) if v > 0 => {
                    self.axis(axis).accel_pos_per_sec2 = v;
                    reply("*")
                }
                _ => reply("! Illegal argument"),
            },
            ("PU" | "TU", true) => {
                let v = self.cfg.max_speed_pos_per_sec;
                Outcome::Reply(self.value(v, format!("Maximum {word} speed is {v} positions/sec")))
            }
            ("PL" | "TL", true) => {
                let v = self.cfg.lower_speed_pos_per_sec;
                Outcome::Reply(self.value(v, format!("Minimum {word} speed is {v} positions/sec")))
            }
            ("PB" | "TB", true) => {
                let v = self.cfg.base_speed_pos_per_sec;
                Outcome::Reply(self.value(v, format!("{word} base speed is {v} positions/sec")))
            }
            ("PR" | "TR", true) => {
                let r = self.cfg.arcsec_per_position;
                Outcome::Reply(self.value(r, format!("{r} seconds arc per {word} position")))
            }
            ("PN" | "TN", true) => {
                let v = self.limits(axis).0;
                Outcome::Reply(self.value(v, format!("Minimum {word} position is {v}")))
            }
            ("PX" | "TX", true) => {
                let v = self.limits(axis).1;
                Outcome::Reply(self.value(v, format!("Maximum {word} position is {v}")))
            }
            ("PH" | "TH", true) => {
                let h = self.hold[axis as usize];
                let name = match h {
                    'O' => "OFF",
                    'L' => "LOW",
                    _ => "REGULAR",
                };
                Outcome::Reply(self.value(h, format!("{word} hold power is {name}")))
            }
            ("PH" | "TH", false) => match arg.to_ascii_uppercase().as_str() {
                m @ ("R" | "L" | "O") => {
                    self.hold[axis as usize] = m.chars().next().unwrap_or('R');
                    reply("*")
                }
                _ => reply("! Illegal argument"),
            },
            ("FT", true) => {
                self.verbose = false;
                reply("*")
            }
            ("FV", true) => {
                self.verbose = true;
                reply("* Verbose mode")
            }
            ("EE", true) => {
                self.echo = true;
                reply("*")
            }
            ("ED", true) => {
                self.echo = false;
                reply("*")
            }
            ("I" | "S" | "CI" | "CV", true) => reply("*"),
            ("H", true) => {
                self.pan.halt(now);
                self.tilt.halt(now);
                reply("*")
            }
            ("HP" | "HT", true) => {
                let a = if cmd == "HT" { Axis::Tilt } else { Axis::Pan };
                self.axis(a).halt(now);
                reply("*")
            }
            ("A", true) => Outcome::Later(Deferred::Await),
            ("R", true) => {
                self.homing_until = now.plus_secs(self.cfg.homing_secs);
                self.pan.place(0);
                self.tilt.place(0);
                Outcome::Later(Deferred::Reset)
            }
            ("V", true) => Outcome::Reply(format!("* {}", self.cfg.version)),
            ("O", true) => Outcome::Reply(self.value("12.0 31", "Voltage 12.0 V, temperature 31 C".into())),
            _ => reply("! Illegal argument"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_split_at_the_longest_known_name() {
        assert_eq!(split_command("PP1200"), Some(("PP", "1200")));
        assert_eq!(split_command("HP"), Some(("HP", "")));
        assert_eq!(split_command("PHO"), Some(("PH", "O")));
        assert_eq!(split_command("ZZ"), None);
    }

    #[test]
    fn limits_and_speed_refusals_use_the_units_wording() {
        let mut u = UnitSim::new(SimConfig::default(), ClockTime::ZERO);
        let text = |o: Outcome| match o {
            Outcome::Reply(s) => s,
            Outcome::Later(d) => format!("{d:?}"),
        };
        assert_eq!(text(u.execute("PP3091", ClockTime::ZERO)), "! Maximum allowable Pan position is 3090");
        assert_eq!(text(u.execute("TP-908", ClockTime::ZERO)), "! Minimum allowable Tilt position is -907");
        assert_eq!(text(u.execute("PS601", ClockTime::ZERO)), "! Pan speed cannot exceed 600 pos/sec");
        assert_eq!(text(u.execute("PP", ClockTime::ZERO)), "* Current Pan position is 0");
        u.execute("FT", ClockTime::ZERO);
        assert_eq!(text(u.execute("TX", ClockTime::ZERO)), "* 604");
    }
}
