//! Driver settings that the unit cannot tell us. Everything it can tell us (resolution,
//! limits, speed limits, version) is read from it at configuration instead.

use crate::protocol::Delimiter;

#[derive(Debug, Clone, PartialEq)]
pub struct FlirConfig {
    pub delimiter: Delimiter,
    /// Real-time bound on one reply. A reply is under 80 bytes: ~80 ms at 9600 baud.
    pub reply_timeout_secs: f64,
    /// Real-time bound on getting back in step after a timeout (a late reply must
    /// have landed by then).
    pub resync_timeout_secs: f64,
    /// Real-time bound on the power-on banner and start-up homing (~30 s on a D46).
    pub startup_timeout_secs: f64,
    /// Real-time bound on `R` (a recalibration sweep, ~30 s).
    pub reset_timeout_secs: f64,
    /// The protocol has no query for the highest acceleration; this is the ceiling
    /// the driver allows (the D46 default is 2000 pos/s²).
    pub max_accel_pos_per_sec2: i64,
    /// A move counts as stalled once it takes twice its trapezoid time plus this.
    pub stall_grace_secs: f64,
}

impl Default for FlirConfig {
    fn default() -> Self {
        FlirConfig {
            delimiter: Delimiter::Space,
            reply_timeout_secs: 1.0,
            resync_timeout_secs: 5.0,
            startup_timeout_secs: 60.0,
            reset_timeout_secs: 90.0,
            max_accel_pos_per_sec2: 4000,
            stall_grace_secs: 1.0,
        }
    }
}
