//! A simulated FLIR PTU on a pseudo-terminal, served from a thread.
//!
//! At power-on it prints a banner (`Initializing...`) and homes for `homing_secs` of
//! clock time, during which commands get no answer at all (silence, not `!` text).
//! Echo and verbose feedback are on until `ED` / `FT`. Motion is computed from the
//! injected clock (see `axis`); only the I/O poll and the late-reply fault use real
//! time. Faults are switched through the [`SimHandle`]: garbage lines before replies,
//! replies replaced by garbage, silence, late replies, position sets refused as
//! limit errors, a baud rate the unit expects (it stays silent when the client's
//! differs), and a stall (the axis stops half way and so never reaches its goal).

mod axis;
mod unit;

use crate::unit::Axis;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;
use unit::{Deferred, Outcome, UnitSim};
use vilcap_api::{Clock, WallClock};
use vilcap_serial::Pty;

/// One unit's figures (D46 by default, from devices.md).
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    pub baud: u32,
    pub banner: String,
    /// Clock seconds of start-up homing (and of an `R` sweep).
    pub homing_secs: f64,
    pub arcsec_per_position: f64,
    pub pan_min_pos: i64,
    pub pan_max_pos: i64,
    pub tilt_min_pos: i64,
    pub tilt_max_pos: i64,
    pub max_speed_pos_per_sec: i64,
    pub base_speed_pos_per_sec: i64,
    pub lower_speed_pos_per_sec: i64,
    pub default_speed_pos_per_sec: i64,
    pub default_accel_pos_per_sec2: i64,
    /// Dead band on a change of direction, positions (0: none).
    pub backlash_pos: i64,
    pub initial_pan_pos: i64,
    pub initial_tilt_pos: i64,
    pub version: String,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            baud: 9600,
            banner: "Initializing...".into(),
            homing_secs: 2.0,
            arcsec_per_position: 185.1428,
            pan_min_pos: -3090,
            pan_max_pos: 3090,
            tilt_min_pos: -907,
            tilt_max_pos: 604,
            max_speed_pos_per_sec: 600,
            base_speed_pos_per_sec: 100,
            lower_speed_pos_per_sec: 0,
            default_speed_pos_per_sec: 500,
            default_accel_pos_per_sec2: 2000,
            backlash_pos: 0,
            initial_pan_pos: 0,
            initial_tilt_pos: 0,
            version: "Pan-Tilt Controller v3.5.2 (vilcap simulated D46)".into(),
        }
    }
}

#[derive(Debug, Clone, Default)]
struct Faults {
    garbage_before_reply: Option<String>,
    garble_replies: bool,
    silent: bool,
    reply_delay: Duration,
    expected_baud: Option<u32>,
}

/// What a test may read back.
#[derive(Debug, Clone, PartialEq)]
pub struct SimState {
    pub pan_pos: i64,
    pub tilt_pos: i64,
    pub pan_target_pos: i64,
    pub tilt_target_pos: i64,
    /// Where the loads are, after backlash.
    pub pan_load_pos: i64,
    pub tilt_load_pos: i64,
    pub moving: bool,
    pub homing: bool,
    pub echo: bool,
    pub verbose: bool,
    pub pan_speed_pos_per_sec: i64,
    pub pan_accel_pos_per_sec2: i64,
    /// Every command token received, in order (answered or not).
    pub commands: Vec<String>,
    /// Tokens that got no answer because the unit was homing.
    pub ignored_while_homing: u64,
    /// Input dropped because the client's baud rate was not the unit's.
    pub ignored_for_baud: u64,
}

struct Shared {
    unit: UnitSim,
    faults: Faults,
    commands: Vec<String>,
    ignored_while_homing: u64,
    ignored_for_baud: u64,
}

pub struct SimHandle {
    shared: Arc<Mutex<Shared>>,
    clock: Arc<dyn Clock>,
    slave_path: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    shared.lock().unwrap_or_else(|p| p.into_inner())
}

impl SimHandle {
    /// The path a driver opens.
    pub fn slave_path(&self) -> &str {
        &self.slave_path
    }
    fn with<T>(&self, f: impl FnOnce(&mut Shared) -> T) -> T {
        f(&mut lock(&self.shared))
    }
    pub fn state(&self) -> SimState {
        let now = self.clock.now();
        self.with(|s| {
            let moving = !s.unit.at_rest(now);
            SimState {
                pan_pos: s.unit.pan.position(now),
                tilt_pos: s.unit.tilt.position(now),
                pan_target_pos: s.unit.pan.target(),
                tilt_target_pos: s.unit.tilt.target(),
                pan_load_pos: s.unit.pan.load_position(),
                tilt_load_pos: s.unit.tilt.load_position(),
                moving,
                homing: now < s.unit.homing_until,
                echo: s.unit.echo,
                verbose: s.unit.verbose,
                pan_speed_pos_per_sec: s.unit.pan.speed_pos_per_sec,
                pan_accel_pos_per_sec2: s.unit.pan.accel_pos_per_sec2,
                commands: s.commands.clone(),
                ignored_while_homing: s.ignored_while_homing,
                ignored_for_baud: s.ignored_for_baud,
            }
        })
    }
    /// Lines of `text` written before every reply (None: off).
    pub fn set_garbage_before_replies(&self, text: Option<&str>) {
        self.with(|s| s.faults.garbage_before_reply = text.map(str::to_string));
    }
    /// Replace every reply with garbage that is neither `*` nor `!`.
    pub fn set_garble_replies(&self, on: bool) {
        self.with(|s| s.faults.garble_replies = on);
    }
    /// Read commands and answer nothing (and do nothing).
    pub fn set_silent(&self, on: bool) {
        self.with(|s| s.faults.silent = on);
    }
    /// Hold every reply back by this much real time.
    pub fn set_reply_delay_secs(&self, secs: f64) {
        self.with(|s| s.faults.reply_delay = Duration::from_secs_f64(secs.max(0.0)));
    }
    /// Refuse every position set with `! Maximum allowable … position is …`.
    pub fn set_refuse_positions(&self, on: bool) {
        self.with(|s| s.unit.refuse_positions = on);
    }
    /// The baud rate the unit runs at from now on (as if reconfigured): a client at
    /// another rate gets silence.
    pub fn set_unit_baud(&self, baud: u32) {
        self.with(|s| s.faults.expected_baud = Some(baud));
    }
    /// Moves begun on `axis` while set stop half way.
    pub fn set_stall(&self, axis: Axis, on: bool) {
        self.with(|s| s.unit.axis(axis).stall = on);
    }
    /// Serve until the serving thread ends (it ends only on an I/O error).
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for SimHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Splits input into command tokens at space, CR or LF, keeping each delimiter (an
/// echoing unit repeats it).
#[derive(Default)]
struct Tokens {
    pending: Vec<u8>,
}

impl Tokens {
    fn next(&mut self) -> Option<(String, u8)> {
        loop {
            let end = self.pending.iter().position(|b| matches!(b, b' ' | b'\r' | b'\n'))?;
            let delim = self.pending[end];
            let token: Vec<u8> = self.pending.drain(..=end).take(end).collect();
            if !token.is_empty() {
                return Some((String::from_utf8_lossy(&token).into_owned(), delim));
            }
        }
    }
}

struct Server {
    pty: Pty,
    shared: Arc<Mutex<Shared>>,
    clock: Arc<dyn Clock>,
    stop: Arc<AtomicBool>,
    tokens: Tokens,
    /// Replies waiting on the clock (`A`, `R`), with their echo prefix.
    deferred: Vec<(Deferred, String)>,
}

impl Server {
    fn run(mut self) {
        let mut buf = [0u8; 512];
        while !self.stop.load(Ordering::SeqCst) {
            // The poll bounds how long a stop or a due deferred reply waits.
            let n = match self.pty.read_timeout(&mut buf, Duration::from_millis(10)) {
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => 0,
                Err(_) => return,
            };
            if n > 0 && self.baud_matches() {
                self.tokens.pending.extend_from_slice(&buf[..n]);
                while let Some((token, delim)) = self.tokens.next() {
                    self.serve(&token, delim);
                }
            }
            self.send_due_deferred();
        }
    }

    fn baud_matches(&mut self) -> bool {
        let mut s = lock(&self.shared);
        let expected = s.faults.expected_baud.unwrap_or(s.unit.cfg.baud);
        if self.pty.client_baud() == Some(expected) {
            return true;
        }
        s.ignored_for_baud += 1;
        false
    }

    fn serve(&mut self, token: &str, delim: u8) {
        let now = self.clock.now();
        let (reply, faults) = {
            let mut s = lock(&self.shared);
            s.commands.push(token.to_string());
            if now < s.unit.homing_until {
                s.ignored_while_homing += 1;
                return;
            }
            if s.faults.silent {
                return;
            }
            let echo = if s.unit.echo { format!("{token}{}", delim as char) } else { String::new() };
            match s.unit.execute(token, now) {
                Outcome::Reply(body) => (format!("{echo}{body}"), s.faults.clone()),
                Outcome::Later(d) => {
                    self.deferred.push((d, echo));
                    return;
                }
            }
        };
        self.write_reply(&reply, &faults);
    }

    fn write_reply(&mut self, reply: &str, faults: &Faults) {
        if !faults.reply_delay.is_zero() {
            // A late reply is a real-time fault: the driver's real-time bound must see it.
            std::thread::sleep(faults.reply_delay);
        }
        let mut out = String::new();
        if let Some(g) = &faults.garbage_before_reply {
            out.push_str(g);
            out.push_str("\r\n");
        }
        if faults.garble_replies {
            out.push_str("#~%garbled&~#\r\n");
        } else {
            out.push_str(reply);
            out.push_str("\r\n");
        }
        // A client that went away is not the simulator's error; keep serving.
        let _ = self.pty.write_all(out.as_bytes());
    }

    fn send_due_deferred(&mut self) {
        if self.deferred.is_empty() {
            return;
        }
        let now = self.clock.now();
        let (due, faults) = {
            let mut s = lock(&self.shared);
            let homing = now < s.unit.homing_until;
            let at_rest = s.unit.at_rest(now);
            let (due, waiting): (Vec<_>, Vec<_>) = self.deferred.drain(..).partition(|(d, _)| match d {
                Deferred::Await => at_rest,
                Deferred::Reset => !homing,
            });
            self.deferred = waiting;
            (due, s.faults.clone())
        };
        for (d, echo) in due {
            let body = match d {
                Deferred::Await => "*",
                Deferred::Reset => "!T!T!P!P*",
            };
            self.write_reply(&format!("{echo}{body}"), &faults);
        }
    }
}

/// Start a simulated unit on a fresh pseudo-terminal; it powers on at once (banner,
/// then homing on `clock`).
pub fn spawn(config: SimConfig, clock: Arc<dyn Clock>) -> std::io::Result<SimHandle> {
    let mut pty = Pty::open()?;
    let slave_path = pty.slave_path().to_string();
    pty.write_all(format!("{}\r\n", config.banner).as_bytes())?;
    let shared = Arc::new(Mutex::new(Shared {
        unit: UnitSim::new(config, clock.now()),
        faults: Faults::default(),
        commands: Vec::new(),
        ignored_while_homing: 0,
        ignored_for_baud: 0,
    }));
    let stop = Arc::new(AtomicBool::new(false));
    let server = Server { pty, shared: shared.clone(), clock: clock.clone(), stop: stop.clone(), tokens: Tokens::default(), deferred: Vec::new() };
    let thread = std::thread::Builder::new().name("ptu-flir-sim".into()).spawn(move || server.run())?;
    Ok(SimHandle { shared, clock, slave_path, stop, thread: Some(thread) })
}

/// Serve one unit on the wall clock until the process is stopped, printing the path
/// to open first (for `vilcap sim pan-tilt --protocol flir`).
pub fn serve_forever(config: SimConfig) -> std::io::Result<()> {
    let handle = spawn(config, Arc::new(WallClock::new()))?;
    println!("{}", handle.slave_path());
    handle.wait();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_split_at_each_delimiter_and_keep_it() {
        let mut t = Tokens::default();
        t.pending.extend_from_slice(b"PP100 TP-5\rV\nPP");
        assert_eq!(t.next(), Some(("PP100".into(), b' ')));
        assert_eq!(t.next(), Some(("TP-5".into(), b'\r')));
        assert_eq!(t.next(), Some(("V".into(), b'\n')));
        assert_eq!(t.next(), None, "an unfinished token waits for its delimiter");
    }
}
