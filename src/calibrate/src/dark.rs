//! The dark signal: a bias plus dark current times exposure, from capped frames (no
//! light) at several exposures. Each frame is reduced to its mean above the pedestal;
//! the line through (exposure, mean) is fitted by least squares, and the measured means
//! are kept, so the capture subtracts what was measured inside the measured range and
//! the line outside it (`vilcap_scene::calibration::DarkModel`).

use crate::error::CalibrateError;
use vilcap_scene::calibration::{DarkModel, DARK_FORMAT_VERSION};

/// One dark frame reduced: its exposure and its mean, pedestal included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DarkLevel {
    pub exposure_secs: f64,
    pub mean_counts: f64,
}

/// A dark frame's mean count (pedestal included).
pub fn dark_level(samples: &[u16], exposure_secs: f64) -> Result<DarkLevel, CalibrateError> {
    if samples.is_empty() {
        return Err(CalibrateError::invalid("samples", "an empty frame"));
    }
    let mean_counts = samples.iter().map(|z| f64::from(*z)).sum::<f64>() / samples.len() as f64;
    Ok(DarkLevel { exposure_secs, mean_counts })
}

/// The dark model from frames at two or more distinct exposures (any order; frames of
/// one exposure are averaged).
pub fn fit_dark(levels: &[DarkLevel], pedestal_counts: f64) -> Result<DarkModel, CalibrateError> {
    if let Some(bad) = levels.iter().find(|l| !(l.exposure_secs.is_finite() && l.exposure_secs >= 0.0 && l.mean_counts.is_finite())) {
        return Err(CalibrateError::invalid("exposure_secs", format!("{bad:?}: exposures are finite and not negative, means finite")));
    }
    // One mean per exposure, in increasing order.
    let mut sorted: Vec<DarkLevel> = levels.to_vec();
    sorted.sort_by(|a, b| a.exposure_secs.total_cmp(&b.exposure_secs));
    let mut exposures: Vec<f64> = Vec::new();
    let mut means: Vec<(f64, usize)> = Vec::new();
    for l in &sorted {
        match exposures.last() {
            Some(t) if *t == l.exposure_secs => {
                let m = means.last_mut().expect("one mean per exposure");
                *m = (m.0 + l.mean_counts - pedestal_counts, m.1 + 1);
            }
            _ => {
                exposures.push(l.exposure_secs);
                means.push((l.mean_counts - pedestal_counts, 1));
            }
        }
    }
    let dark: Vec<f64> = means.iter().map(|(s, n)| s / *n as f64).collect();
    if exposures.len() < 2 {
        return Err(CalibrateError::invalid("levels", format!("{} distinct exposure(s): a bias and a dark current need two", exposures.len())));
    }
    let n = exposures.len() as f64;
    let (mt, md) = (exposures.iter().sum::<f64>() / n, dark.iter().sum::<f64>() / n);
    let stt: f64 = exposures.iter().map(|t| (t - mt).powi(2)).sum();
    let std: f64 = exposures.iter().zip(&dark).map(|(t, d)| (t - mt) * (d - md)).sum();
    // Noise can tip a tiny dark current below zero; there is no negative dark current.
    let rate = (std / stt).max(0.0);
    let model = DarkModel {
        format_version: DARK_FORMAT_VERSION,
        bias_counts: md - rate * mt,
        dark_current_counts_per_sec: rate,
        measured_exposures_secs: exposures,
        measured_dark_counts: dark,
    };
    model.validate().map_err(|e| CalibrateError::invalid("levels", e.to_string()))?;
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_through_the_means_and_the_means_kept() {
        // Bias 1.5 counts, 10 counts/s, pedestal 64; two frames at 0.5 s average.
        let at = |t: f64, extra: f64| DarkLevel { exposure_secs: t, mean_counts: 64.0 + 1.5 + 10.0 * t + extra };
        let m = fit_dark(&[at(1.0, 0.0), at(0.001, 0.0), at(0.5, 0.2), at(0.5, -0.2)], 64.0).unwrap();
        assert!((m.dark_current_counts_per_sec - 10.0).abs() < 1e-9 && (m.bias_counts - 1.5).abs() < 1e-9, "{m:?}");
        assert_eq!(m.measured_exposures_secs, vec![0.001, 0.5, 1.0]);
        assert!((m.dark_counts_at(0.5) - 6.5).abs() < 1e-9);
        assert!((m.dark_counts_at(2.0) - 21.5).abs() < 1e-9, "the line outside the measured range");
    }

    #[test]
    fn one_exposure_or_a_bad_value_is_refused() {
        let l = DarkLevel { exposure_secs: 0.1, mean_counts: 65.0 };
        assert!(fit_dark(&[l, l], 64.0).unwrap_err().to_string().contains("two"));
        let bad = DarkLevel { exposure_secs: -1.0, mean_counts: 65.0 };
        assert!(fit_dark(&[l, bad], 64.0).is_err());
        assert!(dark_level(&[], 0.1).is_err());
    }
}
