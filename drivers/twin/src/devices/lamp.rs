//! The projector lamp's brightness over a run: it warms up from a share of its light
//! toward full, with a time constant, and dims slowly as it ages (drift). Every light the
//! projector puts out follows it — the screen's, its black level's and flare's, the
//! frame code's on the witness card — and room light does not.
//!
//! Time is the run's clock from zero (the lamp is switched on at the start of the run),
//! so a resumed dry run, whose poses run on their planned times, sees the same lamp as an
//! uninterrupted one.
//!
//! `b(t) = (1 − (1 − b₀) e^{−t/τ}) · (1 − d · t / 3600 s)`, clamped at 0.

use vilcap_api::ClockTime;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LampModel {
    /// `b₀`: the share of full brightness at switch-on (1: no warm-up).
    pub start_fraction: f64,
    /// `τ`: the warm-up's time constant (0: none).
    pub warmup_secs: f64,
    /// `d`: the share of brightness lost per hour.
    pub drift_fraction_per_hour: f64,
}

impl Default for LampModel {
    /// A lamp that is always at full brightness.
    fn default() -> Self {
        LampModel { start_fraction: 1.0, warmup_secs: 0.0, drift_fraction_per_hour: 0.0 }
    }
}

impl LampModel {
    pub fn brightness_at(&self, t: ClockTime) -> f64 {
        let secs = t.secs_f64();
        let warm = if self.warmup_secs > 0.0 { 1.0 - (1.0 - self.start_fraction) * (-secs / self.warmup_secs).exp() } else { 1.0 };
        (warm * (1.0 - self.drift_fraction_per_hour * secs / 3600.0)).max(0.0)
    }

    /// The brightness averaged over `[start, start + duration_secs]` (Simpson's rule:
    /// exact for the drift, and to ~1e-9 for a warm-up far slower than an exposure).
    pub fn mean_over(&self, start: ClockTime, duration_secs: f64) -> f64 {
        let at = |f: f64| self.brightness_at(start.plus_secs(duration_secs * f));
        (at(0.0) + 4.0 * at(0.5) + at(1.0)) / 6.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lamp_warms_toward_full_and_then_drifts_down() {
        let lamp = LampModel { start_fraction: 0.8, warmup_secs: 60.0, drift_fraction_per_hour: 0.01 };
        assert!((lamp.brightness_at(ClockTime::ZERO) - 0.8).abs() < 1e-12);
        let after = |s: f64| lamp.brightness_at(ClockTime::from_secs_f64(s));
        // One time constant: 1 − 0.2/e, times the drift of a minute.
        assert!((after(60.0) - (1.0 - 0.2 / std::f64::consts::E) * (1.0 - 0.01 / 60.0)).abs() < 1e-12);
        // Warm after ten: only the drift is left, 1 % an hour.
        assert!((after(3600.0) - 0.99).abs() < 1e-6);
        assert_eq!(LampModel::default().brightness_at(ClockTime::from_secs_f64(1e5)), 1.0);
        let mean = lamp.mean_over(ClockTime::from_secs_f64(10.0), 2.0);
        assert!(mean > after(10.0) && mean < after(12.0));
    }
}
