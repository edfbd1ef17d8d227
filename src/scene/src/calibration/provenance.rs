//! Where a calibration came from: when, by which build, true values from the twin or
//! measured, from which inputs, and how well the fits agreed (residuals, each named with
//! its unit so a number is never read in the wrong one).

use super::error::Fault;
use crate::input_error::InputErrorKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CalibrationSource {
    /// Written by the digital twin: the true values it simulates with.
    TwinTruth,
    /// Fitted by the calibration suite from images.
    Measured,
}

/// Units a residual's name may end with.
pub const RESIDUAL_UNITS: &[&str] = &["_px", "_m", "_rad", "_counts", "_electrons", "_rel", "_secs", "_counts_per_sec"];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// RFC 3339 in UTC, `YYYY-MM-DDTHH:MM:SSZ` (fractions allowed).
    pub created_utc: String,
    pub software_version: String,
    pub source: CalibrationSource,
    /// Image files or run folders the calibration was fitted from.
    #[serde(default)]
    pub inputs: Vec<String>,
    /// Name (with unit) → value, e.g. `reprojection_rms_px = 0.21`.
    #[serde(default)]
    pub residuals: BTreeMap<String, f64>,
}

impl Provenance {
    pub fn validate(&self) -> Result<(), Fault> {
        if !looks_like_utc(&self.created_utc) {
            return Err(Fault::invalid("created_utc", format!("`{}` is not a UTC time like 2025-01-31T12:00:00Z", self.created_utc)));
        }
        if self.software_version.trim().is_empty() {
            return Err(Fault::invalid("software_version", "cannot be empty"));
        }
        for (name, value) in &self.residuals {
            if !RESIDUAL_UNITS.iter().any(|u| name.ends_with(u) && name.len() > u.len()) {
                return Err(Fault::new(InputErrorKind::Unit, name, format!("residual `{name}` has no unit; end its name with one of {}", RESIDUAL_UNITS.join(", "))).under("residuals"));
            }
            if !value.is_finite() {
                return Err(Fault::invalid(name, "not a finite number").under("residuals"));
            }
        }
        Ok(())
    }
}

fn looks_like_utc(s: &str) -> bool {
    let b = s.as_bytes();
    let digits = |r: std::ops::Range<usize>| r.clone().all(|i| b.get(i).is_some_and(u8::is_ascii_digit));
    b.len() >= 20
        && digits(0..4)
        && b[4] == b'-'
        && digits(5..7)
        && b[7] == b'-'
        && digits(8..10)
        && b[10] == b'T'
        && digits(11..13)
        && b[13] == b':'
        && digits(14..16)
        && b[16] == b':'
        && digits(17..19)
        && s.ends_with('Z')
}
