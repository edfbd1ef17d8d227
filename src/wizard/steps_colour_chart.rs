//! The camera-from-probe colour transform `C` from the colour chart on its tag mount
//! (`bench::calibration_chart`: the ColorChecker's 24 colours between two rows of
//! tag36h11 tags, 0.5 m before the camera under the reference lamp, the mono camera
//! behind each of its three colour filters).
//!
//! Needs the camera's intrinsics from the set (the patches are found through them);
//! divides by the set's camera flat field where there is one (else the notes say the
//! lens's fall-off across the chart is in `C`'s fit). Checks: every patch read (24),
//! the fit's relative residual over the patches (≤ `MAX_FIT_RMS_REL`: a 3 × 3 that does
//! not explain the chart means a misread patch, a chart in the shade, or a camera far
//! from a linear colour response), the chart's pose residual (≤ `MAX_POSE_RMS_PX`),
//! nothing at the ADC's top and the brightest pixel under 90 % of the camera's capacity
//! (the well clips first on the twin's sensor).

use super::step::{camera_entry, Preview, StepContext, StepId, StepOutcome};
use super::steps_camera::accuracy;
use crate::bench::calibration_chart::{measure_colour_transform, ChartScene, EXPOSURE_SECS, MAX_FILL_FRACTION, WHITE_FRACTION};
use crate::bench::calibration_views::BoardCameraModel;
use crate::bench::figure::Bound;
use std::collections::BTreeMap;
use vilcap_apriltag::twin_board::WHITE_REFLECTANCE;
use vilcap_calibrate::ColourChart;
use vilcap_scene::calibration::condition_number;

/// The fit's RMS relative residual over the patches.
pub const MAX_FIT_RMS_REL: f64 = 0.03;
/// The chart's pose: RMS of its tag corners' reprojection, pixels.
pub const MAX_POSE_RMS_PX: f64 = 1.0;

/// The chart before the step's camera, lit and printed as the twin has it.
fn chart_scene(ctx: &StepContext) -> Result<ChartScene, String> {
    let world = ctx.rig.world.as_ref().ok_or_else(|| format!("rig {}: no [world], so the twin has no chart to show", ctx.rig.rig.name))?;
    let model = BoardCameraModel::from_rig(ctx.rig, ctx.camera, EXPOSURE_SECS, WHITE_REFLECTANCE, WHITE_FRACTION)?;
    ChartScene::new(model, ColourChart::classic(), &world.spec.camera_from_probe_rel)
}

/// The chart now through the green filter: the live preview.
pub(super) fn look_colour_chart(ctx: &StepContext, k: usize) -> Result<Preview, String> {
    let scene = chart_scene(ctx)?;
    let seed = vilcap_twin::hash::splitmix64(ctx.step_seed(StepId::ColourTransform) ^ 0x100C ^ k as u64);
    let shots = scene.shoot(1, 1, seed, ctx.threads)?;
    let gray = vilcap_apriltag::frame_to_gray(&shots.green_frame).map_err(|e| e.to_string())?;
    Ok(Preview::from_gray(&gray, "the colour chart now (green filter)".into()))
}

/// `C` from `lit_frames` (default 4) and `capped_frames` (default 4) frames of the chart
/// per colour filter.
pub fn colour_transform(ctx: &StepContext) -> Result<StepOutcome, String> {
    let lit = ctx.param(StepId::ColourTransform, "lit_frames")?;
    let capped = ctx.param(StepId::ColourTransform, "capped_frames")?;
    let intrinsics = ctx
        .so_far
        .camera(ctx.camera)
        .and_then(|c| c.intrinsics.clone())
        .ok_or_else(|| format!("camera `{}` has no intrinsics in the calibration yet: the chart's patches are found through them (run `intrinsics` first)", ctx.camera))?;
    let scene = chart_scene(ctx)?;
    let shots = scene.shoot(lit, capped, ctx.step_seed(StepId::ColourTransform), ctx.threads)?;
    let mut notes = Vec::new();
    let flat: Option<Vec<f64>> = ctx.so_far.camera(ctx.camera).and_then(|c| c.flat_field.as_ref()).map(|f| f.map.image.channels[0].1.iter().map(|g| f64::from(*g)).collect());
    if flat.is_none() {
        notes.push("no camera flat field in the calibration yet: the lens's fall-off across the chart is left in the patches (redo this step once it is calibrated)".into());
    }
    let fit = measure_colour_transform(&scene.chart, &shots, &intrinsics, flat.as_deref(), ctx.threads)?;
    let m = &fit.measurement;
    let spread = m.patches.iter().flat_map(|p| p.spread_rel).fold(0.0f64, f64::max);
    let transform = fit.fit.transform.clone();
    let cond = condition_number(&transform.matrix());
    let checks = vec![
        accuracy("colour_chart_patches_read", m.patches.len() as f64, "patches", Bound::AtLeast(scene.chart.patch_count() as f64)),
        accuracy("colour_transform_fit_rms_rel", fit.fit.rms_rel, "ratio", Bound::AtMost(MAX_FIT_RMS_REL)),
        accuracy("colour_transform_fit_max_rel", fit.fit.max_rel, "ratio", Bound::Reported),
        accuracy("colour_chart_pose_rms_px", m.pose_rms_px, "px", Bound::AtMost(MAX_POSE_RMS_PX)),
        accuracy("colour_chart_tags_used", m.tags_used as f64, "tags", Bound::Reported),
        accuracy("colour_chart_saturated_samples", shots.saturated as f64, "samples", Bound::AtMost(0.0)),
        accuracy("colour_chart_brightest_fill", shots.brightest_fill_fraction, "ratio", Bound::AtMost(MAX_FILL_FRACTION)),
        accuracy("colour_chart_patch_spread_max_rel", spread, "ratio", Bound::Reported),
        accuracy("colour_transform_condition_number", cond, "ratio", Bound::Reported),
    ];
    let residuals = BTreeMap::from([
        ("colour_transform_fit_rms_rel".to_string(), fit.fit.rms_rel),
        ("colour_transform_fit_max_rel".to_string(), fit.fit.max_rel),
        ("colour_chart_pose_rms_px".to_string(), m.pose_rms_px),
    ]);
    let inputs = vec![format!(
        "colour-transform: the 24-patch colour chart (tags 200-203) through three filters, {lit} lit and {capped} capped frames each ({} frames), camera {}",
        shots.frames, ctx.camera
    )];
    let preview = vilcap_apriltag::frame_to_gray(&shots.green_frame).ok().map(|g| Preview::from_gray(&g, "the colour chart (green filter)".into()));
    let name = ctx.camera.to_string();
    let apply = Box::new(move |set: &mut vilcap_scene::calibration::CalibrationSet| {
        camera_entry(set, &name).colour = Some(transform.clone());
    });
    Ok(StepOutcome { checks, residuals, inputs, notes, preview, apply })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wizard::test_support::{accept, check, provenance, twin};
    use vilcap_scene::calibration::CalibrationSet;

    /// On the twin rig with the true intrinsics in the set: `C` within 0.01 of the rig's
    /// after normalisation, the checks passing; without intrinsics the step says what
    /// to run first.
    #[test]
    fn the_colour_chart_step_fills_the_colour_transform() {
        let rig = twin();
        let params = toml::Table::new();
        let empty = CalibrationSet::new("twin", provenance());
        let err = colour_transform(&crate::wizard::test_support::ctx(&rig, 0, 7, &params, &empty)).err().unwrap();
        assert!(err.contains("intrinsics"), "{err}");
        let mut set = CalibrationSet::new("twin", provenance());
        let model = BoardCameraModel::from_rig(&rig, "cam0", EXPOSURE_SECS, WHITE_REFLECTANCE, WHITE_FRACTION).unwrap();
        camera_entry(&mut set, "cam0").intrinsics = Some(model.intrinsics);
        let so_far = set.clone();
        let out = colour_transform(&crate::wizard::test_support::ctx(&rig, 0, 7, &params, &so_far)).unwrap();
        assert!(out.checks.iter().all(|f| f.passes()), "{:?}", out.checks);
        assert_eq!(check(&out, "colour_chart_patches_read"), 24.0);
        accept(&out, &mut set);
        let got = set.camera("cam0").unwrap().colour.clone().unwrap().camera_from_probe;
        let truth = rig.world.as_ref().unwrap().spec.camera_from_probe_rel;
        assert!(vilcap_calibrate::unit_green_matrix_error(&got, &truth) < 0.01, "{got:?} vs {truth:?}");
    }
}
