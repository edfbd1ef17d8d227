//! The projector's per-channel response `g`: the light of drive value `k/255` for
//! `k = 0..=255`, relative (the scale is in `M`). Non-decreasing, so it can be inverted;
//! flat steps (common at the knee) are allowed and invert to their lowest drive.
//! Between table entries `g` is linear in the drive.

use super::error::{all_finite, check_version, Fault};
use serde::{Deserialize, Serialize};

pub const PROJECTOR_RESPONSE_FORMAT_VERSION: u32 = 1;
pub const DRIVE_LEVELS: usize = 256;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Red,
    Green,
    Blue,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectorResponse {
    pub format_version: u32,
    /// `g(k/255)` per channel, 256 entries each.
    pub red_rel: Vec<f64>,
    pub green_rel: Vec<f64>,
    pub blue_rel: Vec<f64>,
}

/// A drive value for a wanted response, and whether the wanted value was out of range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// In `[0, 1]`.
    pub drive: f64,
    /// The value was below `g(0)` or above `g(1)` and was clipped (the plan counts these).
    pub clipped: bool,
}

impl ProjectorResponse {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, PROJECTOR_RESPONSE_FORMAT_VERSION, "projector response")?;
        for (key, table) in [("red_rel", &self.red_rel), ("green_rel", &self.green_rel), ("blue_rel", &self.blue_rel)] {
            if table.len() != DRIVE_LEVELS {
                return Err(Fault::invalid(key, format!("needs {DRIVE_LEVELS} entries (k = 0..=255), found {}", table.len())));
            }
            all_finite(key, table)?;
            if let Some(k) = table.windows(2).position(|w| w[1] < w[0]) {
                return Err(Fault::invalid(
                    key,
                    format!("not monotonic: g({}/255) = {} is below g({k}/255) = {}", k + 1, table[k + 1], table[k]),
                ));
            }
            if !(table[DRIVE_LEVELS - 1] > table[0]) {
                return Err(Fault::invalid(key, "response is constant; the channel shows nothing"));
            }
        }
        Ok(())
    }

    pub fn table(&self, channel: Channel) -> &[f64] {
        match channel {
            Channel::Red => &self.red_rel,
            Channel::Green => &self.green_rel,
            Channel::Blue => &self.blue_rel,
        }
    }

    /// `g(k/255)`: what drive level `k` actually shows.
    pub fn level(&self, channel: Channel, k: u8) -> f64 {
        self.table(channel)[k as usize]
    }

    /// `g(drive)`, linear between table entries; drive clamped to `[0, 1]`.
    pub fn forward(&self, channel: Channel, drive: f64) -> f64 {
        let t = self.table(channel);
        let x = drive.clamp(0.0, 1.0) * 255.0;
        let k = (x.floor() as usize).min(DRIVE_LEVELS - 2);
        t[k] + (x - k as f64) * (t[k + 1] - t[k])
    }

    /// The largest `k` with `g(k/255) ≤ value` (`None` below `g(0)`): the HDR split carries
    /// only what a pixel can actually show, rounding down.
    pub fn floor_level(&self, channel: Channel, value: f64) -> Option<u8> {
        let t = self.table(channel);
        let n = t.partition_point(|v| *v <= value);
        n.checked_sub(1).map(|k| k as u8)
    }

    /// `g⁻¹(value)`: the drive in `[0, 1]` whose response is `value`, linear between
    /// entries; on a flat step the lowest drive; outside the range clipped and flagged.
    pub fn inverse(&self, channel: Channel, value: f64) -> Drive {
        let t = self.table(channel);
        let (lo, hi) = (t[0], t[DRIVE_LEVELS - 1]);
        if !(value > lo) {
            return Drive { drive: 0.0, clipped: value < lo || value.is_nan() };
        }
        if value >= hi {
            let first_top = t.partition_point(|v| *v < hi);
            return Drive { drive: first_top as f64 / 255.0, clipped: value > hi };
        }
        // First entry ≥ value; the one before is < value, so the segment is not flat.
        let k = t.partition_point(|v| *v < value);
        let frac = (value - t[k - 1]) / (t[k] - t[k - 1]);
        Drive { drive: ((k - 1) as f64 + frac) / 255.0, clipped: false }
    }
}
