//! Per-region scales `S_l`: the screen radiance (camera linear counts per second, pixel
//! with `V = 1`) that a probe level value of 1 stands for in region `l`. Per region, so
//! a dim region is not held to the dimmest pixel of the whole screen.

use super::error::{check_version, Fault};
use serde::{Deserialize, Serialize};

pub const REGION_SCALES_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionScales {
    pub format_version: u32,
    /// `S_l` for region `l = 0, 1, …`.
    pub scales_counts_per_sec: Vec<f64>,
}

impl RegionScales {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, REGION_SCALES_FORMAT_VERSION, "region scales")?;
        if self.scales_counts_per_sec.is_empty() {
            return Err(Fault::invalid("scales_counts_per_sec", "at least one region"));
        }
        match self.scales_counts_per_sec.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            Some(i) => Err(Fault::invalid("scales_counts_per_sec", format!("region {i} has scale {}; scales are positive", self.scales_counts_per_sec[i]))),
            None => Ok(()),
        }
    }

    pub fn scale_counts_per_sec(&self, region: usize) -> Option<f64> {
        self.scales_counts_per_sec.get(region).copied()
    }
}
