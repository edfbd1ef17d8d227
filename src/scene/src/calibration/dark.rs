//! The dark signal in linear counts (after `f⁻¹` and the pedestal): a bias plus dark
//! current times exposure, and, where it was measured, the dark frame's mean at each
//! exposure used. Measured values win inside their range (interpolated between
//! exposures); outside it the linear model answers.

use super::error::{all_finite, check_version, finite, Fault};
use super::response::interpolate;
use serde::{Deserialize, Serialize};

pub const DARK_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DarkModel {
    pub format_version: u32,
    /// Residual offset `b`: what a zero-length exposure reads above the pedestal.
    pub bias_counts: f64,
    pub dark_current_counts_per_sec: f64,
    /// Exposures at which dark frames were measured, strictly increasing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub measured_exposures_secs: Vec<f64>,
    /// Mean dark signal measured at each of those exposures.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub measured_dark_counts: Vec<f64>,
}

impl DarkModel {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, DARK_FORMAT_VERSION, "dark")?;
        finite("bias_counts", self.bias_counts)?;
        finite("dark_current_counts_per_sec", self.dark_current_counts_per_sec)?;
        if self.dark_current_counts_per_sec < 0.0 {
            return Err(Fault::invalid("dark_current_counts_per_sec", "dark current cannot be negative"));
        }
        if self.measured_exposures_secs.len() != self.measured_dark_counts.len() {
            return Err(Fault::invalid("measured_dark_counts", "needs one value per measured exposure"));
        }
        all_finite("measured_exposures_secs", &self.measured_exposures_secs)?;
        all_finite("measured_dark_counts", &self.measured_dark_counts)?;
        let t = &self.measured_exposures_secs;
        if t.first().is_some_and(|v| *v < 0.0) {
            return Err(Fault::invalid("measured_exposures_secs", "exposures cannot be negative"));
        }
        if let Some(i) = t.windows(2).position(|w| !(w[1] > w[0])) {
            return Err(Fault::invalid("measured_exposures_secs", format!("not strictly increasing at entry {}", i + 1)));
        }
        Ok(())
    }

    /// Mean dark signal of an exposure of `exposure_secs`, in linear counts.
    pub fn dark_counts_at(&self, exposure_secs: f64) -> f64 {
        let t = &self.measured_exposures_secs;
        match (t.first(), t.last()) {
            (Some(lo), Some(hi)) if exposure_secs >= *lo && exposure_secs <= *hi => {
                interpolate(t, &self.measured_dark_counts, exposure_secs)
            }
            _ => self.bias_counts + self.dark_current_counts_per_sec * exposure_secs,
        }
    }
}
