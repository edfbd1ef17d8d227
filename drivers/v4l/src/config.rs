//! What a rig says about one V4L2 camera. Checked before the device is opened, so a
//! configuration that cannot work is a typed error, not a surprise at the first grab.

use crate::error::V4lError;
use std::path::PathBuf;

/// How the device's `V4L2_CID_GAIN` units relate to decibels. V4L2 leaves the gain's
/// unit to each driver, so only the rig (from the sensor's datasheet or a
/// measurement) can say it; without one, gain is left as the device has it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainScale {
    /// Decibels per device gain unit (positive).
    pub db_per_unit: f64,
    /// The device gain value that is 0 dB.
    pub units_at_0_db: i64,
}

impl GainScale {
    pub fn units_to_db(&self, units: i64) -> f64 {
        (units - self.units_at_0_db) as f64 * self.db_per_unit
    }
    /// The nearest device value to `gain_db`.
    pub fn db_to_units(&self, gain_db: f64) -> i64 {
        (gain_db / self.db_per_unit).round() as i64 + self.units_at_0_db
    }
}

/// How to reach one camera and how to stream from it.
#[derive(Debug, Clone, PartialEq)]
pub struct V4lConfig {
    /// The rig's name for this camera (in errors and frame metadata).
    pub name: String,
    /// The device node, e.g. `/dev/video0` (better: a stable `/dev/v4l/by-id/...` link).
    pub device: PathBuf,
    /// Buffers to ask the kernel for (it may grant more). More buffers tolerate a
    /// slower reader; every one of them may hold a stale frame a grab must drain.
    pub buffer_count: u32,
    /// dB per gain unit; `None` refuses any gain but 0 dB (meaning "as the device has it").
    pub gain: Option<GainScale>,
    /// Fresh frames to discard after an exposure or gain change: sensors apply a new
    /// setting one or two frames late, and V4L2 does not say which frame has it.
    pub settle_frames: u32,
    /// Counts the camera adds to every sample (its black level), for `FrameMeta`.
    pub pedestal_counts: f64,
}

impl V4lConfig {
    pub fn new(name: impl Into<String>, device: impl Into<PathBuf>) -> Self {
        V4lConfig {
            name: name.into(),
            device: device.into(),
            buffer_count: 4,
            gain: None,
            settle_frames: 2,
            pedestal_counts: 0.0,
        }
    }

    /// Whether this configuration can work at all.
    pub fn validate(&self) -> Result<(), V4lError> {
        let fail = |reason: String| Err(V4lError::Config { device: self.name.clone(), reason });
        if self.name.trim().is_empty() {
            return fail("the camera has no name".into());
        }
        if self.device.as_os_str().is_empty() {
            return fail("no device path (e.g. /dev/video0)".into());
        }
        if !(2..=32).contains(&self.buffer_count) {
            return fail(format!(
                "buffer_count = {} (need 2 to 32: one held by the reader, at least one for the driver)",
                self.buffer_count
            ));
        }
        if let Some(g) = self.gain {
            if !(g.db_per_unit.is_finite() && g.db_per_unit > 0.0) {
                return fail(format!("gain db_per_unit = {} (must be finite and positive)", g.db_per_unit));
            }
        }
        if !self.pedestal_counts.is_finite() || self.pedestal_counts < 0.0 {
            return fail(format!("pedestal_counts = {} (must be finite and not negative)", self.pedestal_counts));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_configuration_is_valid() {
        V4lConfig::new("cam", "/dev/video0").validate().unwrap();
    }

    #[test]
    fn configurations_that_cannot_work_are_refused_naming_why() {
        let base = V4lConfig::new("cam", "/dev/video0");
        let cases = [
            (V4lConfig { name: " ".into(), ..base.clone() }, "no name"),
            (V4lConfig { device: PathBuf::new(), ..base.clone() }, "no device path"),
            (V4lConfig { buffer_count: 1, ..base.clone() }, "buffer_count = 1"),
            (V4lConfig { buffer_count: 33, ..base.clone() }, "buffer_count = 33"),
            (V4lConfig { gain: Some(GainScale { db_per_unit: 0.0, units_at_0_db: 0 }), ..base.clone() }, "db_per_unit"),
            (V4lConfig { gain: Some(GainScale { db_per_unit: f64::NAN, units_at_0_db: 0 }), ..base.clone() }, "db_per_unit"),
            (V4lConfig { pedestal_counts: -1.0, ..base.clone() }, "pedestal"),
        ];
        for (config, why) in cases {
            match config.validate() {
                Err(V4lError::Config { reason, .. }) => assert!(reason.contains(why), "{reason}"),
                other => panic!("{why}: {other:?}"),
            }
        }
    }

    #[test]
    fn gain_units_and_decibels_convert_both_ways() {
        let g = GainScale { db_per_unit: 0.1, units_at_0_db: 16 };
        assert_eq!(g.units_to_db(16), 0.0);
        assert!((g.units_to_db(116) - 10.0).abs() < 1e-12);
        assert_eq!(g.db_to_units(10.0), 116);
        assert_eq!(g.db_to_units(0.04), 16);
        assert_eq!(g.db_to_units(-1.6), 0);
    }
}
