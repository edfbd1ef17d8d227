//! The camera response `f` (linear counts → output counts above the pedestal) from an
//! exposure sweep of a steady, uniform scene: the light is fixed, so the linear signal is
//! proportional to the exposure, and the means trace `f` itself. A machine-vision
//! camera's means lie on a line through the origin (dark current included: it grows with
//! exposure too) and the result is `Identity`; otherwise a table, its linear axis scaled
//! by the slope of the two shortest exposures (where any curve is nearest its tangent).
//! Frames with clipped pixels are left out: past the clip `f` is not invertible.

use crate::error::CalibrateError;
use vilcap_scene::calibration::{CameraResponse, ResponseModel, RESPONSE_FORMAT_VERSION};

/// Fewest unclipped exposures a response fit takes.
pub const MIN_RESPONSE_SAMPLES: usize = 5;
/// Means below this many counts above the pedestal are read-noise and offset, not the
/// curve: left out.
pub const RESPONSE_FLOOR_COUNTS: f64 = 8.0;

/// One frame of the sweep, reduced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponseSample {
    pub exposure_secs: f64,
    /// Mean count above the pedestal.
    pub mean_counts: f64,
    /// Some pixel reached the sensor's top.
    pub clipped: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ResponseFit {
    pub response: CameraResponse,
    /// The line through the origin's slope, counts per second.
    pub slope_counts_per_sec: f64,
    /// Worst relative distance of a used mean from that line.
    pub max_rel_deviation: f64,
    pub samples_used: usize,
    /// Frames with a pixel at the clip, left out.
    pub samples_clipped: usize,
}

/// The frame reduced to a sample: its mean above the pedestal and whether a pixel
/// reached `clip_counts` (the ADC's end, or the well in counts where photon transfer
/// measured it).
pub fn response_sample(samples: &[u16], exposure_secs: f64, pedestal_counts: f64, clip_counts: f64) -> Result<ResponseSample, CalibrateError> {
    if samples.is_empty() {
        return Err(CalibrateError::invalid("samples", "an empty frame"));
    }
    let mean = samples.iter().map(|z| f64::from(*z)).sum::<f64>() / samples.len() as f64;
    Ok(ResponseSample { exposure_secs, mean_counts: mean - pedestal_counts, clipped: samples.iter().any(|z| f64::from(*z) >= clip_counts) })
}

/// Fit the response; `linear_tolerance_rel` is how far from the line the means may lie
/// for the camera to count as linear (`Identity`).
pub fn fit_camera_response(samples: &[ResponseSample], linear_tolerance_rel: f64) -> Result<ResponseFit, CalibrateError> {
    if let Some(bad) = samples.iter().find(|s| !(s.exposure_secs.is_finite() && s.exposure_secs > 0.0 && s.mean_counts.is_finite())) {
        return Err(CalibrateError::invalid("exposure_secs", format!("{bad:?}: exposures positive and finite, means finite")));
    }
    let mut used: Vec<ResponseSample> = samples.iter().copied().filter(|s| !s.clipped && s.mean_counts >= RESPONSE_FLOOR_COUNTS).collect();
    used.sort_by(|a, b| a.exposure_secs.total_cmp(&b.exposure_secs));
    used.dedup_by(|b, a| a.exposure_secs == b.exposure_secs);
    if used.len() < MIN_RESPONSE_SAMPLES {
        return Err(CalibrateError::TooFewSamples { input: "unclipped exposures above the floor".into(), found: used.len(), need: MIN_RESPONSE_SAMPLES });
    }
    let (stz, stt) = used.iter().fold((0.0, 0.0), |(a, b), s| (a + s.exposure_secs * s.mean_counts, b + s.exposure_secs * s.exposure_secs));
    let slope = stz / stt;
    if !(slope > 0.0) {
        return Err(CalibrateError::Unphysical { quantity: "response", reason: format!("the means do not grow with exposure (slope {slope} counts/s)") });
    }
    let max_rel_deviation = used.iter().map(|s| (s.mean_counts / (slope * s.exposure_secs) - 1.0).abs()).fold(0.0, f64::max);
    let response = if max_rel_deviation <= linear_tolerance_rel {
        CameraResponse::identity()
    } else {
        // Scale the linear axis by the shortest exposures' slope; (0, 0) anchors black.
        let tangent = (used[0].mean_counts + used[1].mean_counts) / (used[0].exposure_secs + used[1].exposure_secs);
        let mut linear_counts = vec![0.0];
        let mut response_counts = vec![0.0];
        for s in &used {
            let (x, z) = (tangent * s.exposure_secs, s.mean_counts);
            if z <= *response_counts.last().expect("anchored") {
                return Err(CalibrateError::Unphysical { quantity: "response", reason: format!("the mean at {} s ({z} counts) is not above the shorter exposure's: the light changed or the camera is not monotone", s.exposure_secs) });
            }
            linear_counts.push(x);
            response_counts.push(z);
        }
        CameraResponse { format_version: RESPONSE_FORMAT_VERSION, model: ResponseModel::Table, linear_counts, response_counts }
    };
    Ok(ResponseFit { response, slope_counts_per_sec: slope, max_rel_deviation, samples_used: used.len(), samples_clipped: samples.iter().filter(|s| s.clipped).count() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(f: impl Fn(f64) -> f64, rate: f64) -> Vec<ResponseSample> {
        (0..12).map(|k| 1e-3 * 2f64.powi(k)).map(|t| {
            let z = f(rate * t);
            ResponseSample { exposure_secs: t, mean_counts: z.min(4000.0), clipped: z >= 4000.0 }
        }).collect()
    }

    #[test]
    fn a_linear_camera_is_identity_and_clipped_frames_are_left_out() {
        let fit = fit_camera_response(&sweep(|x| x, 3000.0), 0.005).unwrap();
        assert_eq!(fit.response.model, ResponseModel::Identity);
        assert!((fit.slope_counts_per_sec / 3000.0 - 1.0).abs() < 1e-12);
        assert!(fit.samples_clipped > 0 && fit.samples_used >= MIN_RESPONSE_SAMPLES, "{fit:?}");
    }

    #[test]
    fn a_curved_camera_gets_a_table_that_inverts_its_curve() {
        // A gamma-like curve, linear near black.
        let f = |x: f64| 4000.0 * (x / 4000.0).powf(0.8);
        let fit = fit_camera_response(&sweep(f, 3000.0), 0.005).unwrap();
        assert_eq!(fit.response.model, ResponseModel::Table);
        fit.response.validate().unwrap();
        // f⁻¹ of each mean is proportional to the exposure: the linear signal comes back.
        let used: Vec<ResponseSample> = sweep(f, 3000.0).into_iter().filter(|s| !s.clipped && s.mean_counts >= RESPONSE_FLOOR_COUNTS).collect();
        let ratios: Vec<f64> = used.iter().map(|s| fit.response.inverse(s.mean_counts) / s.exposure_secs).collect();
        for r in &ratios {
            assert!((r / ratios[0] - 1.0).abs() < 1e-9, "{ratios:?}");
        }
    }

    #[test]
    fn too_few_or_unphysical_sweeps_are_refused() {
        let short: Vec<ResponseSample> = sweep(|x| x, 3000.0).into_iter().take(3).collect();
        let r = fit_camera_response(&short, 0.005);
        assert!(matches!(r, Err(CalibrateError::TooFewSamples { .. })), "{r:?}");
        let mut wobbly = sweep(|x| 4000.0 * (x / 4000.0).powf(0.8), 3000.0);
        wobbly[6].mean_counts = wobbly[5].mean_counts - 1.0;
        assert!(matches!(fit_camera_response(&wobbly, 0.005), Err(CalibrateError::Unphysical { .. })));
        let bad = [ResponseSample { exposure_secs: -1.0, mean_counts: 1.0, clipped: false }];
        assert!(matches!(fit_camera_response(&bad, 0.005), Err(CalibrateError::InvalidInput { .. })));
    }
}
