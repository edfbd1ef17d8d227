//! The camera's response `f` on the twin: an exposure sweep (1 ms doubling up to the
//! camera's longest) of a steady, uniform grey card, each frame reduced to its mean above
//! the pedestal and whether it clipped, fitted by `vilcap_calibrate::fit_camera_response`.
//! A linear camera gives `Identity`; a curved one a table.

use super::step::{camera_entry, StepContext, StepId, StepOutcome};
use super::steps_camera::{accuracy, twin_camera};
use crate::bench::figure::Bound;
use std::collections::BTreeMap;
use vilcap_calibrate::{fit_camera_response, response_sample, MIN_RESPONSE_SAMPLES};
use vilcap_scene::calibration::ResponseModel;
use vilcap_twin::sensor::Image;

/// How far the means may lie from a line for the camera to count as linear.
pub const LINEAR_TOLERANCE_REL: f64 = 0.01;
/// The card's light: the capacity reached at this exposure, so the sweep's top clips.
const CAPACITY_AT_SECS: f64 = 0.2;
/// The card is a patch of this many pixels a side (its mean is what counts).
const PATCH_PX: u32 = 128;
const FIRST_EXPOSURE_SECS: f64 = 1e-3;
/// A pixel this close to the ceiling (as a share of it above the pedestal) is clipped.
const CLIP_FRACTION: f64 = 0.98;

/// Parameters: `frames_per_exposure` (default 2).
///
/// Checks: unclipped exposures above the floor used (at least `MIN_RESPONSE_SAMPLES`
/// + 1: the fit needs its samples and one to spare); at least one clipped frame (the
/// sweep reached the top, so the range was covered).
pub fn camera_response(ctx: &StepContext) -> Result<StepOutcome, String> {
    let frames = ctx.param(StepId::CameraResponse, "frames_per_exposure")?;
    let cam = twin_camera(ctx)?;
    let sensor = &cam.sensor;
    let photons_per_sec = cam.capacity_electrons() / (sensor.quantum_efficiency * CAPACITY_AT_SECS);
    let card = Image::filled(PATCH_PX, PATCH_PX, photons_per_sec).map_err(|e| e.to_string())?;
    let mut exposures = Vec::new();
    let mut t = FIRST_EXPOSURE_SECS.max(cam.spec.exposure_min_secs);
    while t <= cam.spec.exposure_max_secs.min(4.0 * CAPACITY_AT_SECS) {
        exposures.push(t);
        t *= 2.0;
    }
    let seed = ctx.step_seed(StepId::CameraResponse);
    let mut frames_taken = Vec::new();
    for (i, t) in exposures.iter().enumerate() {
        for k in 0..frames {
            let draw = vilcap_twin::hash::splitmix64(seed ^ ((i as u64) << 20) ^ k as u64);
            frames_taken.push((*t, sensor.expose(&card, *t, draw, ctx.threads).map_err(|e| e.to_string())?.samples));
        }
    }
    // The clip: the sweep's ceiling (its top frames are meant to reach it; a full well
    // can fill below the ADC's end), or the well photon transfer measured, if lower.
    let ceiling = frames_taken.iter().flat_map(|(_, z)| z.iter()).copied().max().map_or(f64::from(sensor.saturation_counts()), f64::from);
    let mut clip_counts = sensor.pedestal_counts + CLIP_FRACTION * (ceiling - sensor.pedestal_counts);
    if let Some(p) = ctx.so_far.camera(ctx.camera).and_then(|c| c.photon_transfer.as_ref()) {
        clip_counts = clip_counts.min(sensor.pedestal_counts + CLIP_FRACTION * p.full_well_electrons / p.electrons_per_count);
    }
    let samples = frames_taken
        .iter()
        .map(|(t, z)| response_sample(z, *t, sensor.pedestal_counts, clip_counts).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let fit = fit_camera_response(&samples, LINEAR_TOLERANCE_REL).map_err(|e| format!("camera-response: {e}"))?;
    let used_exposures = fit.samples_used;
    let checks = vec![
        accuracy("camera_response_exposures_used", used_exposures as f64, "exposures", Bound::AtLeast((MIN_RESPONSE_SAMPLES + 1) as f64)),
        accuracy("camera_response_clipped_frames", fit.samples_clipped as f64, "frames", Bound::AtLeast(1.0)),
        accuracy("camera_response_max_rel_deviation", fit.max_rel_deviation, "ratio", Bound::Reported),
        accuracy("camera_response_slope_counts_per_sec", fit.slope_counts_per_sec, "counts/s", Bound::Reported),
    ];
    let model = match fit.response.model {
        ResponseModel::Identity => format!("linear within {} % (identity)", LINEAR_TOLERANCE_REL * 100.0),
        ResponseModel::Table => format!("curved: a table of {} entries", fit.response.linear_counts.len()),
    };
    let residuals = BTreeMap::from([("max_deviation_rel".to_string(), fit.max_rel_deviation)]);
    let inputs = vec![format!(
        "camera-response: {frames} frame(s) of a uniform card at each of {} exposures from {} to {} s, camera {}",
        exposures.len(),
        exposures[0],
        exposures[exposures.len() - 1],
        ctx.camera
    )];
    let notes = vec![format!("the response is {model}")];
    let (name, response) = (ctx.camera.to_string(), fit.response);
    let apply = Box::new(move |set: &mut vilcap_scene::calibration::CalibrationSet| camera_entry(set, &name).response = Some(response.clone()));
    Ok(StepOutcome { checks, residuals, inputs, notes, preview: None, apply })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wizard::test_support::{ctx, empty_set, twin};

    /// The twin's sensor is linear up to its clip: the step finds `Identity`, having
    /// swept into the clip; the table goes into the camera's entry.
    #[test]
    fn the_twins_linear_camera_gives_an_identity_response() {
        let (rig, mut set, params) = (twin(), empty_set(), toml::Table::new());
        let outcome = camera_response(&ctx(&rig, 0, 3, &params, &set)).unwrap();
        assert!(outcome.passes(), "{:?}", outcome.checks.iter().map(ToString::to_string).collect::<Vec<_>>());
        let deviation = outcome.checks.iter().find(|c| c.name == "camera_response_max_rel_deviation").unwrap().value;
        assert!(deviation < LINEAR_TOLERANCE_REL / 2.0, "{deviation}");
        (outcome.apply)(&mut set);
        assert_eq!(set.camera("cam0").unwrap().response.as_ref().unwrap().model, ResponseModel::Identity);
        set.validate().unwrap();
    }
}
