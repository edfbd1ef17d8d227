//! The clock that owns time.
//!
//! A dry run must not wait out a capture's hours, yet simulators must compute device
//! state (a moving axis, a warming lamp) from time. So time is a participant protocol:
//! everyone who waits on time waits on the engine's clock. The wall clock sleeps; the
//! virtual clock is a discrete-event clock that jumps to the earliest registered
//! deadline once every participant is blocked. Transports keep real-time timeouts as
//! safety bounds; those are not part of the schedule.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// A point on a clock's own time line, in integer nanoseconds so that schedules are
/// exact and reproducible (a float sum would depend on the order of additions).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ClockTime {
    pub nanos: u64,
}

impl ClockTime {
    pub const ZERO: ClockTime = ClockTime { nanos: 0 };

    pub fn from_secs_f64(secs: f64) -> Self {
        ClockTime { nanos: secs_to_nanos(secs) }
    }
    pub fn secs_f64(self) -> f64 {
        self.nanos as f64 * 1e-9
    }
    /// This time plus a non-negative duration in seconds (negative counts as zero).
    pub fn plus_secs(self, secs: f64) -> Self {
        ClockTime { nanos: self.nanos.saturating_add(secs_to_nanos(secs)) }
    }
    /// Seconds from `earlier` to `self` (zero if `earlier` is later).
    pub fn secs_since(self, earlier: ClockTime) -> f64 {
        self.nanos.saturating_sub(earlier.nanos) as f64 * 1e-9
    }
}

/// Seconds to whole nanoseconds, rounded; negative and NaN durations are zero.
pub fn secs_to_nanos(secs: f64) -> u64 {
    if secs.is_nan() || secs <= 0.0 {
        0
    } else {
        (secs * 1e9).round().min(u64::MAX as f64) as u64
    }
}

pub trait Clock: Send + Sync {
    fn now(&self) -> ClockTime;
    /// Block the calling participant until the clock reads at least `deadline`.
    fn sleep_until(&self, deadline: ClockTime);
    /// Whether this clock is virtual (a dry run) or the wall.
    fn is_virtual(&self) -> bool;

    fn sleep_secs(&self, secs: f64) {
        let deadline = self.now().plus_secs(secs);
        self.sleep_until(deadline);
    }
}

/// Real time, measured from the clock's creation.
#[derive(Debug, Clone)]
pub struct WallClock {
    epoch: Instant,
}

impl WallClock {
    pub fn new() -> Self {
        WallClock { epoch: Instant::now() }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> ClockTime {
        ClockTime { nanos: self.epoch.elapsed().as_nanos().min(u64::MAX as u128) as u64 }
    }
    fn sleep_until(&self, deadline: ClockTime) {
        let now = self.now();
        if deadline > now {
            std::thread::sleep(Duration::from_nanos(deadline.nanos - now.nanos));
        }
    }
    fn is_virtual(&self) -> bool {
        false
    }
}

#[derive(Debug, Default)]
struct VirtualState {
    now: ClockTime,
    /// Participants that are neither sleeping nor idle: while any runs, time stands.
    running: usize,
    /// Sleeping participants by deadline (a multiset).
    deadlines: BTreeMap<ClockTime, usize>,
}

impl VirtualState {
    /// Jump to the earliest deadline when nobody runs. The woken participants are
    /// counted as running here, under the lock, so no second jump can happen before
    /// they have had their turn.
    fn maybe_advance(&mut self) -> bool {
        if self.running > 0 {
            return false;
        }
        let Some((&earliest, _)) = self.deadlines.iter().next() else { return false };
        if earliest > self.now {
            self.now = earliest;
        }
        let due: Vec<ClockTime> = self.deadlines.range(..=self.now).map(|(t, _)| *t).collect();
        for t in due {
            self.running += self.deadlines.remove(&t).unwrap_or(0);
        }
        true
    }
}

#[derive(Debug, Default)]
struct VirtualInner {
    state: Mutex<VirtualState>,
    changed: Condvar,
}

/// A discrete-event clock. The handle that creates it counts as one running
/// participant (the engine); simulators running threads of their own `join` it.
#[derive(Debug, Clone)]
pub struct VirtualClock {
    inner: Arc<VirtualInner>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
#[error("the virtual clock cannot be set while {sleepers} participant(s) sleep on it")]
pub struct RebaseWhileSleeping {
    pub sleepers: usize,
}

impl VirtualClock {
    pub fn new() -> Self {
        let clock = VirtualClock { inner: Arc::new(VirtualInner::default()) };
        clock.lock().running = 1;
        clock
    }

    fn lock(&self) -> MutexGuard<'_, VirtualState> {
        // A participant that panicked leaves the counts as they were; time goes on.
        self.inner.state.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Register another participant (a simulator thread). It runs until it sleeps or
    /// declares itself idle; dropping the handle leaves.
    pub fn join(&self) -> Participant {
        self.lock().running += 1;
        Participant { clock: self.clone() }
    }

    /// Set the time directly, forwards or backwards. The engine does this at the start
    /// of a pose so that time-dependent simulated state is a function of the pose's
    /// planned time, the same in a resumed run as in an uninterrupted one. Refused while
    /// anyone sleeps on the clock (their deadlines would lose their meaning).
    pub fn set_time(&self, t: ClockTime) -> Result<(), RebaseWhileSleeping> {
        let mut s = self.lock();
        let sleepers: usize = s.deadlines.values().sum();
        if sleepers > 0 {
            return Err(RebaseWhileSleeping { sleepers });
        }
        s.now = t;
        Ok(())
    }

    fn leave_running(&self) {
        let mut s = self.lock();
        s.running = s.running.saturating_sub(1);
        if s.maybe_advance() {
            self.inner.changed.notify_all();
        }
    }

    fn enter_running(&self) {
        self.lock().running += 1;
    }
}

impl Default for VirtualClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for VirtualClock {
    fn now(&self) -> ClockTime {
        self.lock().now
    }

    fn sleep_until(&self, deadline: ClockTime) {
        let mut s = self.lock();
        if deadline <= s.now {
            return;
        }
        *s.deadlines.entry(deadline).or_insert(0) += 1;
        s.running = s.running.saturating_sub(1);
        if s.maybe_advance() {
            self.inner.changed.notify_all();
        }
        // Woken participants were moved back to `running` by whoever advanced.
        while s.now < deadline {
            s = self.inner.changed.wait(s).unwrap_or_else(|p| p.into_inner());
        }
    }

    fn is_virtual(&self) -> bool {
        true
    }
}

/// A registered participant of a virtual clock other than its creator.
#[derive(Debug)]
pub struct Participant {
    clock: VirtualClock,
}

impl Participant {
    pub fn clock(&self) -> &VirtualClock {
        &self.clock
    }

    /// Run `wait` (a blocking read on a transport, say) as idle: time may jump while
    /// this participant waits for bytes rather than for time.
    pub fn idle_while<T>(&self, wait: impl FnOnce() -> T) -> T {
        self.clock.leave_running();
        let out = wait();
        self.clock.enter_running();
        out
    }
}

impl Drop for Participant {
    fn drop(&mut self) {
        self.clock.leave_running();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lone_sleeper_jumps_to_its_deadline_at_once() {
        let clock = VirtualClock::new();
        let started = Instant::now();
        clock.sleep_secs(3600.0);
        assert_eq!(clock.now(), ClockTime::from_secs_f64(3600.0));
        assert!(started.elapsed() < Duration::from_secs(1));
    }

    #[test]
    fn time_waits_for_a_running_participant_then_goes_to_the_earliest_deadline() {
        let clock = VirtualClock::new();
        let sim = clock.join();
        let engine = {
            let clock = clock.clone();
            std::thread::spawn(move || {
                clock.sleep_secs(10.0);
                clock.now()
            })
        };
        // The simulator still runs, so the engine's sleep cannot have advanced time.
        std::thread::sleep(Duration::from_millis(50));
        assert_eq!(clock.now(), ClockTime::ZERO);
        // The simulator sleeps to an earlier deadline: time goes there first.
        sim.clock().sleep_secs(4.0);
        assert_eq!(clock.now(), ClockTime::from_secs_f64(4.0));
        drop(sim);
        assert_eq!(engine.join().unwrap(), ClockTime::from_secs_f64(10.0));
    }

    #[test]
    fn an_idle_participant_does_not_hold_time() {
        let clock = VirtualClock::new();
        let sim = clock.join();
        let c2 = clock.clone();
        let t = sim.idle_while(move || {
            c2.sleep_secs(2.0);
            c2.now()
        });
        assert_eq!(t, ClockTime::from_secs_f64(2.0));
    }

    #[test]
    fn set_time_is_refused_while_someone_sleeps() {
        let clock = VirtualClock::new();
        let sim = clock.join();
        let c2 = clock.clone();
        let sleeper = std::thread::spawn(move || c2.sleep_secs(5.0));
        while clock.lock().deadlines.is_empty() {
            std::thread::yield_now();
        }
        assert_eq!(clock.set_time(ClockTime::ZERO), Err(RebaseWhileSleeping { sleepers: 1 }));
        drop(sim);
        sleeper.join().unwrap();
        clock.set_time(ClockTime::from_secs_f64(1.0)).unwrap();
        assert_eq!(clock.now(), ClockTime::from_secs_f64(1.0));
    }

    #[test]
    fn nanosecond_conversion_rounds_and_clamps() {
        assert_eq!(secs_to_nanos(-1.0), 0);
        assert_eq!(secs_to_nanos(f64::NAN), 0);
        assert_eq!(secs_to_nanos(1.5e-9), 2);
        assert_eq!(ClockTime::from_secs_f64(2.5).secs_since(ClockTime::from_secs_f64(1.0)), 1.5);
    }
}
