//! Two (or more) simulated X-series servos behind one pseudo-terminal, served from a
//! thread: PING, READ, WRITE, SYNC_READ and SYNC_WRITE on each servo's control table,
//! with faults switched through the handle (garbage before a reply, silence, a late
//! reply, a corrupted CRC, a stall; and a baud mismatch, checked against the baud the
//! client set on the shared termios, as a real bus would stay silent).

use crate::decoder::Decoder;
use crate::packet::{inst, ErrorKind, Packet, StatusError, StatusPacket, BROADCAST_ID};
pub use crate::sim_servo::ServoConfig;
use crate::sim_servo::SimServo;
use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use vilcap_api::{Clock, ClockTime, WallClock};
use vilcap_serial::Pty;

/// The simulated bus.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The servos' baud rate; a client at another rate gets no answer.
    pub baud: u32,
    pub servos: Vec<ServoConfig>,
}

impl Default for SimConfig {
    /// Pan = ID 1 (XM430-W350), tilt = ID 2 (XL430-W250), both limited to ±90°
    /// around the middle, starting a little off zero so that homing is a real move.
    fn default() -> Self {
        let servo = |id, model_number, initial_position, velocity_limit| ServoConfig {
            id,
            model_number,
            firmware: 45,
            min_position: 1024,
            max_position: 3072,
            initial_position,
            initial_goal_position: 2048,
            velocity_limit,
            backlash_steps: 2.0,
        };
        SimConfig { baud: 57600, servos: vec![servo(1, 1020, 2148, 200), servo(2, 1060, 1998, 265)] }
    }
}

/// Bytes sent before a reply when the garbage fault is on: noise with partial
/// headers in it, as a bus glitch or another device's chatter would leave.
pub const GARBAGE: [u8; 9] = [0x00, 0xFF, 0x13, 0xFF, 0xFF, 0xFD, 0x42, 0xAA, 0xFF];

#[derive(Debug, Default, Clone)]
struct Faults {
    garbage: bool,
    silent: bool,
    reply_delay_secs: f64,
    corrupt_replies: u32,
}

struct Shared {
    servos: Vec<SimServo>,
    faults: Faults,
    baud: u32,
    /// Instruction packets handled (answered or not), for tests that must wait until
    /// the simulator has caught up, without sleeping.
    handled: u64,
}

struct Inner {
    shared: Mutex<Shared>,
    changed: Condvar,
    clock: Arc<dyn Clock>,
}

impl Inner {
    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// A running simulator. Dropping it stops the thread.
pub struct SimHandle {
    slave_path: String,
    inner: Arc<Inner>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<io::Result<()>>>,
}

/// Start serving `config` on a new pseudo-terminal, dynamics on `clock`.
pub fn spawn(config: SimConfig, clock: Arc<dyn Clock>) -> io::Result<SimHandle> {
    let pty = Pty::open()?;
    let slave_path = pty.slave_path().to_string();
    let inner = Arc::new(Inner {
        shared: Mutex::new(Shared {
            servos: config.servos.into_iter().map(SimServo::new).collect(),
            faults: Faults::default(),
            baud: config.baud,
            handled: 0,
        }),
        changed: Condvar::new(),
        clock,
    });
    let stop = Arc::new(AtomicBool::new(false));
    let thread = {
        let (inner, stop) = (inner.clone(), stop.clone());
        std::thread::Builder::new().name("dynamixel-sim".into()).spawn(move || serve(pty, &inner, &stop))?
    };
    Ok(SimHandle { slave_path, inner, stop, thread: Some(thread) })
}

/// Serve on the wall clock until the process is stopped: prints the path a client
/// opens, then blocks (for `vilcap sim pan-tilt --protocol dynamixel`).
pub fn serve_forever(config: SimConfig) -> io::Result<()> {
    let mut handle = spawn(config, Arc::new(WallClock::new()))?;
    println!("{}", handle.slave_path());
    match handle.thread.take() {
        Some(thread) => thread.join().unwrap_or_else(|_| Err(io::Error::other("the simulator thread panicked"))),
        None => Ok(()),
    }
}

fn serve(mut pty: Pty, inner: &Inner, stop: &AtomicBool) -> io::Result<()> {
    let mut decoder = Decoder::new();
    let mut buf = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        // A short poll, so that a dropped handle stops the thread promptly.
        let n = pty.read_timeout(&mut buf, Duration::from_millis(20))?;
        if n == 0 {
            continue;
        }
        decoder.push(&buf[..n]);
        while let Some(result) = decoder.next_packet() {
            // A corrupted instruction is dropped: without a trustworthy ID no servo
            // can tell that it was addressed.
            let Ok(packet) = result else { continue };
            let client_baud = pty.client_baud();
            let (wire, delay_secs) = {
                let mut s = inner.lock();
                let answer = client_baud == Some(s.baud) && !s.faults.silent;
                let now = inner.clock.now();
                let replies = respond(&mut s.servos, &packet, now);
                let wire = if answer && !replies.is_empty() { Some(frame_replies(&mut s.faults, &replies)) } else { None };
                (wire, s.faults.reply_delay_secs)
            };
            if let Some(wire) = wire {
                if delay_secs > 0.0 {
                    // The late-reply fault is a real-time delay by design.
                    std::thread::sleep(Duration::from_secs_f64(delay_secs));
                }
                pty.write_all(&wire)?;
            }
            inner.lock().handled += 1;
            inner.changed.notify_all();
        }
    }
    Ok(())
}

fn frame_replies(faults: &mut Faults, replies: &[StatusPacket]) -> Vec<u8> {
    let mut wire = Vec::new();
    if faults.garbage {
        wire.extend_from_slice(&GARBAGE);
    }
    for reply in replies {
        let mut bytes = reply.encode();
        if faults.corrupt_replies > 0 {
            faults.corrupt_replies -= 1;
            let last = bytes.len() - 1;
            bytes[last] ^= 0xA5;
        }
        wire.extend_from_slice(&bytes);
    }
    wire
}

fn status(servo: &SimServo, result: Result<Vec<u8>, ErrorKind>) -> StatusPacket {
    let (kind, params) = match result {
        Ok(params) => (None, params),
        Err(kind) => (Some(kind), vec![]),
    };
    StatusPacket::new(servo.config.id, StatusError { hardware_alert: servo.hardware_alert(), kind }, params)
}

fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}

/// The replies the servos on the bus give to one instruction (empty for none).
fn respond(servos: &mut [SimServo], packet: &Packet, now: ClockTime) -> Vec<StatusPacket> {
    let p = &packet.params;
    let mut replies = Vec::new();
    match packet.instruction {
        inst::PING => {
            for s in servos.iter_mut().filter(|s| packet.id == BROADCAST_ID || s.config.id == packet.id) {
                s.refresh(now);
                let m = s.config.model_number.to_le_bytes();
                replies.push(status(s, Ok(vec![m[0], m[1], s.config.firmware])));
            }
        }
        inst::SYNC_READ if p.len() >= 4 => {
            let (address, length) = (u16_at(p, 0), u16_at(p, 2));
            for &id in &p[4..] {
                if let Some(s) = servos.iter_mut().find(|s| s.config.id == id) {
                    let data = s.read(address, length, now);
                    replies.push(status(s, data));
                }
            }
        }
        inst::SYNC_WRITE if p.len() >= 4 => {
            let (address, length) = (u16_at(p, 0), u16_at(p, 2) as usize);
            // Refused writes go unreported: a sync write has no status packet.
            for chunk in p[4..].chunks_exact(length + 1) {
                if let Some(s) = servos.iter_mut().find(|s| s.config.id == chunk[0]) {
                    let _ = s.write(address, &chunk[1..], now);
                }
            }
        }
        instruction => {
            for s in servos.iter_mut().filter(|s| packet.id == BROADCAST_ID || s.config.id == packet.id) {
                let result = match instruction {
                    inst::READ if p.len() == 4 => s.read(u16_at(p, 0), u16_at(p, 2), now),
                    inst::WRITE if p.len() > 2 => s.write(u16_at(p, 0), &p[2..], now).map(|()| vec![]),
                    inst::READ | inst::WRITE | inst::SYNC_READ | inst::SYNC_WRITE => Err(ErrorKind::DataLength),
                    _ => Err(ErrorKind::Instruction),
                };
                // A broadcast other than PING gets no answer (Protocol 2.0).
                if packet.id != BROADCAST_ID {
                    s.refresh(now);
                    replies.push(status(s, result));
                }
            }
        }
    }
    replies
}

impl SimHandle {
    /// The path a client (the driver, the Python SDK) opens.
    pub fn slave_path(&self) -> &str {
        &self.slave_path
    }

    fn with_servo<T>(&self, id: u8, f: impl FnOnce(&mut SimServo, ClockTime) -> T) -> Option<T> {
        let now = self.inner.clock.now();
        let mut s = self.inner.lock();
        s.servos.iter_mut().find(|s| s.config.id == id).map(|servo| {
            servo.refresh(now);
            f(servo, now)
        })
    }

    /// Send [`GARBAGE`] before every reply.
    pub fn set_garbage(&self, on: bool) {
        self.inner.lock().faults.garbage = on;
    }
    /// Answer nothing.
    pub fn set_silent(&self, on: bool) {
        self.inner.lock().faults.silent = on;
    }
    /// Delay every reply by this many real seconds (0 for none).
    pub fn set_reply_delay_secs(&self, delay_secs: f64) {
        self.inner.lock().faults.reply_delay_secs = delay_secs.max(0.0);
    }
    /// Corrupt the CRC of the next `count` status packets.
    pub fn corrupt_next_replies(&self, count: u32) {
        self.inner.lock().faults.corrupt_replies = count;
    }
    /// Stall or free every servo (see [`crate::sim_servo`]'s stall).
    pub fn set_stall(&self, stalled: bool) {
        let now = self.inner.clock.now();
        for servo in self.inner.lock().servos.iter_mut() {
            servo.set_stalled(stalled, now);
        }
    }
    /// Change the servos' own baud rate (a client at the old rate then gets silence).
    pub fn set_baud(&self, baud: u32) {
        self.inner.lock().baud = baud;
    }

    pub fn present_position(&self, id: u8) -> Option<i32> {
        self.with_servo(id, |s, _| s.present_position())
    }
    /// Where servo `id`'s load is (encoder steps, continuous): the horn's position
    /// less the backlash the last change of direction left.
    pub fn load_position(&self, id: u8) -> Option<f64> {
        self.with_servo(id, |s, _| s.load_steps())
    }
    pub fn goal_position(&self, id: u8) -> Option<i32> {
        self.with_servo(id, |s, _| s.goal_position())
    }
    pub fn torque_enabled(&self, id: u8) -> Option<bool> {
        self.with_servo(id, |s, _| s.torque_enabled())
    }
    pub fn moving(&self, id: u8) -> Option<bool> {
        self.with_servo(id, |s, _| s.moving())
    }
    /// Turn a servo by hand; refused (false) while its torque is on.
    pub fn turn_by_hand(&self, id: u8, position: i32) -> bool {
        self.with_servo(id, |s, now| s.turn_by_hand(position, now)).unwrap_or(false)
    }

    /// Instruction packets handled so far (answered, refused or ignored).
    pub fn packets_handled(&self) -> u64 {
        self.inner.lock().handled
    }

    /// Wait (in real time, at most `timeout`) until at least `count` packets have been
    /// handled, late replies included; false if the bound passed first.
    pub fn wait_for_packets(&self, count: u64, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let mut s = self.inner.lock();
        while s.handled < count {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            s = self.inner.changed.wait_timeout(s, left).unwrap_or_else(|p| p.into_inner()).0;
        }
        true
    }
}

impl Drop for SimHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
