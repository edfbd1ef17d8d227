//! The camera's own steps on the twin: intrinsics, photon transfer, dark, the camera's
//! flat field, and the projector's colour as the camera sees it.
//!
//! Each step measures what the bench measures (`bench::calibration*`, the same
//! functions) but through the rig's own camera: its `[[cameras]]` size, exposure range
//! and pedestal, the `[simulation]` sensor, and the `[world.cameras.<name>]` lens,
//! PSF and vignetting. Its noise comes from `StepContext::step_seed`, so a redo draws
//! anew. The checks are what a person can judge on the spot, without the truth: the
//! fits' own residuals, how much of the image or range was seen, and outliers.

use super::step::{camera_entry, Preview, StepContext, StepId, StepOutcome};
use crate::bench::calibration::{measure_dark, measure_intrinsics, measure_photon_transfer, DARK_EXPOSURES_SECS, FLAT_EXPOSURE_SECS};
use crate::bench::calibration_colour::{measure_projector_colour, ScreenPatch, SweepShots};
use crate::bench::calibration_flat::{measure_camera_flat_field, FlatShots};
use crate::bench::calibration_views::{board, BoardCameraModel, CalibrationScene};
use crate::bench::figure::{Bound, Figure, Kind};
use std::collections::BTreeMap;
use vilcap_apriltag::twin_board::WHITE_REFLECTANCE;
use vilcap_calibrate::{MIN_LINEAR_LEVELS, MIN_RAMP_SAMPLES};
use vilcap_scene::calibration::{condition_number, BlackLevel, FlatField};
use vilcap_scene::world::CameraOptics;
use vilcap_scene::CameraSpec;
use vilcap_twin::sensor::{radial_flat_field, SensorModel};

// ---- checks' bounds (module doc of each step) ----

/// Intrinsics: RMS reprojection residual over every corner.
pub const INTRINSICS_MAX_RMS_PX: f64 = 0.5;
/// Intrinsics: the share of the image the corners' hull covers.
pub const INTRINSICS_MIN_COVERED_FRACTION: f64 = 0.5;
/// Intrinsics: a view whose RMS is above this many times the median, and above
/// `INTRINSICS_OUTLIER_FLOOR_PX`, is an outlier. The floor: on a sharp image the median
/// is ≈ 0.07 px, and an honest view tilted past 50° reaches 0.25 px (the corners'
/// refinement across the foreshortened cells), while one misread tag of 30 moves a view's
/// RMS by more than 0.5 px.
pub const INTRINSICS_OUTLIER_FACTOR: f64 = 3.0;
pub const INTRINSICS_OUTLIER_FLOOR_PX: f64 = 0.5;
/// Intrinsics: the principal point's own standard deviation (OpenCV's).
pub const INTRINSICS_MAX_PRINCIPAL_POINT_STD_PX: f64 = 1.0;
/// Photon transfer: the largest relative residual of a fitted variance.
pub const PHOTON_MAX_REL_RESIDUAL: f64 = 0.02;
/// Dark: the largest distance of a measured dark mean from the fitted line.
pub const DARK_MAX_RESIDUAL_COUNTS: f64 = 0.2;
/// Camera flat field: the map's own relative noise.
pub const FLAT_MAX_NOISE_REL: f64 = 0.01;
/// Camera flat field: the 1st percentile of the map (a target that does not fill the
/// view, or a cap left on, shows as a dark share of the image).
pub const FLAT_MIN_LOW_PERCENTILE_REL: f64 = 0.25;
/// Projector colour: the ramps' scatter about the monotone fit.
pub const COLOUR_MAX_RESPONSE_RMS_REL: f64 = 0.002;
/// Projector colour: mixtures against `M ĝ` (the primaries add).
pub const COLOUR_MAX_MIXING_REL: f64 = 0.005;

/// Light levels of the photon-transfer sweep as shares of the sensor's capacity, the
/// last past it (the linear-range cut is then exercised): `TOP · ((i + 1)/n)²`.
const PHOTON_TOP_FRACTION: f64 = 1.03;
/// Flat field: the light at a pixel with `V = 1`, as a share of the capacity.
const FLAT_FILL_FRACTION: f64 = 0.7;
/// Board views: exposure, and white paper at the image centre as a share of capacity.
const BOARD_EXPOSURE_SECS: f64 = 0.01;
const BOARD_WHITE_FRACTION: f64 = 0.75;

pub(super) fn accuracy(name: &str, value: f64, unit: &str, bound: Bound) -> Figure {
    Figure::new(name, value, unit, bound, Kind::Accuracy)
}

/// The rig's camera as the twin simulates it.
pub(super) struct TwinCamera<'a> {
    pub index: usize,
    pub spec: &'a CameraSpec,
    pub sensor: SensorModel,
    pub optics: Option<&'a CameraOptics>,
}

impl TwinCamera<'_> {
    pub fn size(&self) -> (u32, u32) {
        (self.spec.width_px, self.spec.height_px)
    }

    /// The largest signal the camera reports, electrons: the well or the ADC's end.
    pub fn capacity_electrons(&self) -> f64 {
        self.sensor.capacity_electrons()
    }

    fn clamp_exposure(&self, secs: f64) -> f64 {
        secs.clamp(self.spec.exposure_min_secs, self.spec.exposure_max_secs)
    }

    fn vignetting(&self) -> f64 {
        self.optics.map_or(0.0, |o| o.vignetting_corner_fraction)
    }
}

pub(super) fn twin_camera<'a>(ctx: &StepContext<'a>) -> Result<TwinCamera<'a>, String> {
    let rig = &ctx.rig.rig;
    let index = rig.cameras.iter().position(|c| c.name == ctx.camera).ok_or_else(|| format!("rig {} has no camera `{}`", rig.name, ctx.camera))?;
    let spec = &rig.cameras[index];
    let physics = rig.simulation.as_ref().ok_or_else(|| format!("rig {}: no [simulation], so the twin has no sensor for camera `{}`", rig.name, ctx.camera))?;
    let sensor = vilcap_twin::devices::TwinCameraConfig::from_rig(spec, physics, index, 0)?.sensor;
    let optics = ctx.rig.world.as_ref().and_then(|w| w.spec.cameras.get(&spec.name));
    Ok(TwinCamera { index, spec, sensor, optics })
}

/// Raw counts as grey: 0 at the pedestal, 1 at the ADC's top.
pub(super) fn counts_preview(sensor: &SensorModel, size: (u32, u32), samples: &[u16], caption: String) -> Option<Preview> {
    (samples.len() == size.0 as usize * size.1 as usize).then(|| Preview::from_counts(size.0, size.1, samples, sensor.pedestal_counts, f64::from(sensor.saturation_counts()), caption))
}

fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The board before the rig camera's lens and sensor, as the intrinsics step sees it.
pub(super) fn board_scene(ctx: &StepContext) -> Result<CalibrationScene, String> {
    let model = BoardCameraModel::from_rig(ctx.rig, ctx.camera, BOARD_EXPOSURE_SECS, WHITE_REFLECTANCE, BOARD_WHITE_FRACTION)?;
    CalibrationScene::with_camera(&model, ctx.step_seed(StepId::Intrinsics), ctx.threads)
}

/// What the camera sees of the board now (view `k` of the sweep): the live preview.
/// The screen's white patch as the colour step's camera sees it; for the live preview.
pub(super) fn look_projector_colour(ctx: &StepContext, k: usize) -> Result<Preview, String> {
    let cam = twin_camera(ctx)?;
    let patch = ScreenPatch::new(ctx.rig, cam.index)?;
    let seed = vilcap_twin::hash::splitmix64(ctx.step_seed(StepId::ProjectorColour) ^ 0x100C ^ k as u64);
    let samples = patch.look([1.0; 3], seed)?;
    counts_preview(&patch.sensor, (patch.roi_px, patch.roi_px), &samples, "the screen's white patch now (green)".into()).ok_or_else(|| "the patch's frame is not at its size".to_string())
}

pub(super) fn look_intrinsics(ctx: &StepContext, k: usize) -> Result<Preview, String> {
    let (_, g) = board_scene(ctx)?.observe_with_image(k)?;
    Ok(Preview::from_gray(&g, format!("the board now (view {k})")))
}

/// Camera intrinsics and plumb-bob distortion from `views` (default 30) views of the
/// 6 × 5 tag36h11 board, seen through the rig camera's lens (`[world.cameras.<name>]`:
/// focal length, principal point, k1 k2 p1 p2 k3, PSF, vignetting) and sensor.
///
/// Checks: the RMS reprojection residual (≤ 0.5 px), the corners' hull's share of the
/// image (≥ 0.5), views whose RMS is over 3× the median and over 0.5 px (none; each
/// named in the notes),
/// the principal point's own standard deviation (≤ 1 px). The table keeps the pose
/// (`camera_from_world`) an earlier step may have written.
pub fn intrinsics(ctx: &StepContext) -> Result<StepOutcome, String> {
    let views = ctx.param(StepId::Intrinsics, "views")?;
    let (w, h) = twin_camera(ctx)?.size();
    let mut scene = board_scene(ctx)?;
    let m = measure_intrinsics(&mut scene, views)?;
    let fit = &m.fit;

    let med = median(&fit.view_rms_px);
    let mut notes = Vec::new();
    let mut outliers = 0usize;
    let mut worst = 0.0f64;
    for (view, rms) in m.used_views.iter().zip(&fit.view_rms_px) {
        worst = worst.max(*rms);
        if *rms > INTRINSICS_OUTLIER_FACTOR * med && *rms > INTRINSICS_OUTLIER_FLOOR_PX {
            outliers += 1;
            notes.push(format!(
                "board view {view}: reprojection RMS {rms:.3} px, over {INTRINSICS_OUTLIER_FACTOR}× the median {med:.3} px and over {INTRINSICS_OUTLIER_FLOOR_PX} px; redo without it"
            ));
        }
    }
    for view in &m.dropped_views {
        notes.push(format!("board view {view}: fewer than {} corners detected, left out", vilcap_calibrate::MIN_CORNERS_PER_VIEW));
    }
    let est = &fit.intrinsics;
    let pp_std = fit.std_dev.cx_px.hypot(fit.std_dev.cy_px);
    let focal_std_rel = (fit.std_dev.fx_px / est.fx_px).max(fit.std_dev.fy_px / est.fy_px);
    let checks = vec![
        accuracy("intrinsics_reprojection_rms_px", fit.rms_px, "px", Bound::AtMost(INTRINSICS_MAX_RMS_PX)),
        accuracy("intrinsics_covered_image_fraction", fit.covered.image_fraction, "ratio", Bound::AtLeast(INTRINSICS_MIN_COVERED_FRACTION)),
        accuracy("intrinsics_outlier_views", outliers as f64, "views", Bound::AtMost(0.0)),
        accuracy("intrinsics_principal_point_std_px", pp_std, "px", Bound::AtMost(INTRINSICS_MAX_PRINCIPAL_POINT_STD_PX)),
        accuracy("intrinsics_worst_view_rms_px", worst, "px", Bound::Reported),
        accuracy("intrinsics_focal_std_rel", focal_std_rel, "ratio", Bound::Reported),
        accuracy("intrinsics_views_used", m.used_views.len() as f64, "views", Bound::Reported),
        accuracy("intrinsics_views_dropped", m.dropped_views.len() as f64, "views", Bound::Reported),
        accuracy("intrinsics_fx_px", est.fx_px, "px", Bound::Reported),
        accuracy("intrinsics_fy_px", est.fy_px, "px", Bound::Reported),
        accuracy("intrinsics_cx_px", est.cx_px, "px", Bound::Reported),
        accuracy("intrinsics_cy_px", est.cy_px, "px", Bound::Reported),
    ];
    let residuals = BTreeMap::from([
        ("intrinsics_reprojection_rms_px".to_string(), fit.rms_px),
        ("intrinsics_worst_view_rms_px".to_string(), worst),
        ("intrinsics_principal_point_std_px".to_string(), pp_std),
        ("intrinsics_focal_std_rel".to_string(), focal_std_rel),
        ("intrinsics_covered_image_rel".to_string(), fit.covered.image_fraction),
    ]);
    let b = board();
    let inputs = vec![format!(
        "intrinsics: {views} board views ({} x {} tag36h11, {} mm tags) of camera {} at {w} x {h}, {} used, {} corners",
        b.cols,
        b.rows,
        b.tag_size_m * 1e3,
        ctx.camera,
        m.used_views.len(),
        fit.corners_used()
    )];
    let preview = m.first_view.as_ref().map(|g| Preview::from_gray(g, format!("board view 0 of {views}, as the detector read it")));
    let table = est.clone();
    let name = ctx.camera.to_string();
    let apply = Box::new(move |set: &mut vilcap_scene::calibration::CalibrationSet| {
        let entry = camera_entry(set, &name);
        let mut t = table.clone();
        if let Some(old) = &entry.intrinsics {
            t.camera_from_world = old.camera_from_world;
        }
        entry.intrinsics = Some(t);
    });
    Ok(StepOutcome { checks, residuals, inputs, notes, preview, apply })
}

/// Conversion gain, read noise and saturation capacity (EMVA 1288 photon transfer): a
/// dark pair and `levels` (default 11) pairs of flat fields at 1 ms over the whole
/// sensor, the light stepped as `1.03 · ((i + 1)/n)²` of its capacity (the top one past
/// it, so the linear-range cut has something to cut).
///
/// Checks: levels in the linear range (≥ `MIN_LINEAR_LEVELS`), the largest relative
/// residual of a fitted variance (≤ 0.02).
pub fn photon_transfer(ctx: &StepContext) -> Result<StepOutcome, String> {
    let n = ctx.param(StepId::PhotonTransfer, "levels")?;
    let cam = twin_camera(ctx)?;
    let capacity = cam.capacity_electrons();
    let levels: Vec<f64> = (0..n).map(|i| PHOTON_TOP_FRACTION * capacity * ((i + 1) as f64 / n as f64).powi(2)).collect();
    let fit = measure_photon_transfer(&cam.sensor, cam.size(), &levels, ctx.step_seed(StepId::PhotonTransfer), ctx.threads)?;
    let pt = fit.photon_transfer.clone();
    let notes = fit.levels_excluded.iter().map(|i| format!("level {i} ({:.0} e): beyond the linear range, left out", levels[*i])).collect();
    let checks = vec![
        accuracy("photon_transfer_levels_used", fit.levels_used.len() as f64, "levels", Bound::AtLeast(MIN_LINEAR_LEVELS as f64)),
        accuracy("photon_transfer_max_rel_residual", fit.max_rel_residual, "ratio", Bound::AtMost(PHOTON_MAX_REL_RESIDUAL)),
        accuracy("photon_transfer_levels_excluded", fit.levels_excluded.len() as f64, "levels", Bound::Reported),
        accuracy("photon_transfer_electrons_per_count", pt.electrons_per_count, "e/count", Bound::Reported),
        accuracy("photon_transfer_read_noise_electrons", pt.read_noise_electrons, "e", Bound::Reported),
        accuracy("photon_transfer_full_well_electrons", pt.full_well_electrons, "e", Bound::Reported),
    ];
    let residuals = BTreeMap::from([("photon_transfer_max_residual_rel".to_string(), fit.max_rel_residual)]);
    let (w, h) = cam.size();
    let inputs = vec![format!(
        "photon-transfer: a dark pair and {n} flat-field pairs at {} ms of camera {} at {w} x {h}, {} in the linear range",
        FLAT_EXPOSURE_SECS * 1e3,
        ctx.camera,
        fit.levels_used.len()
    )];
    let name = ctx.camera.to_string();
    let apply = Box::new(move |set: &mut vilcap_scene::calibration::CalibrationSet| camera_entry(set, &name).photon_transfer = Some(pt.clone()));
    Ok(StepOutcome { checks, residuals, inputs, notes, preview: None, apply })
}

/// Bias and dark current: capped frames over the whole sensor at the exposures of 1 ms
/// to 2 s the camera allows, `frames_per_exposure` (default 1) at each.
///
/// Check: the largest distance of a measured dark mean from the fitted line (≤ 0.2
/// counts: a light leak or a non-linear dark shows here).
pub fn dark(ctx: &StepContext) -> Result<StepOutcome, String> {
    let frames = ctx.param(StepId::Dark, "frames_per_exposure")?;
    let cam = twin_camera(ctx)?;
    let exposures: Vec<f64> = DARK_EXPOSURES_SECS.iter().copied().filter(|t| (cam.spec.exposure_min_secs..=cam.spec.exposure_max_secs).contains(t)).collect();
    if exposures.len() < 2 {
        return Err(format!(
            "dark: camera {} allows {} of the exposures {DARK_EXPOSURES_SECS:?} s; a bias and a dark current need two",
            ctx.camera,
            exposures.len()
        ));
    }
    let model = measure_dark(&cam.sensor, cam.size(), &exposures, frames, ctx.step_seed(StepId::Dark), ctx.threads)?;
    let max_residual = model
        .measured_exposures_secs
        .iter()
        .zip(&model.measured_dark_counts)
        .map(|(t, d)| (d - (model.bias_counts + model.dark_current_counts_per_sec * t)).abs())
        .fold(0.0, f64::max);
    let checks = vec![
        accuracy("dark_fit_max_residual_counts", max_residual, "counts", Bound::AtMost(DARK_MAX_RESIDUAL_COUNTS)),
        accuracy("dark_current_counts_per_sec", model.dark_current_counts_per_sec, "counts/s", Bound::Reported),
        accuracy("dark_bias_counts", model.bias_counts, "counts", Bound::Reported),
    ];
    let residuals = BTreeMap::from([("dark_fit_max_residual_counts".to_string(), max_residual)]);
    let (w, h) = cam.size();
    let inputs = vec![format!(
        "dark: {frames} capped frame(s) at each of {} exposures from {} to {} s of camera {} at {w} x {h}",
        exposures.len(),
        exposures[0],
        exposures[exposures.len() - 1],
        ctx.camera
    )];
    let name = ctx.camera.to_string();
    let apply = Box::new(move |set: &mut vilcap_scene::calibration::CalibrationSet| camera_entry(set, &name).dark = Some(model.clone()));
    Ok(StepOutcome { checks, residuals, inputs, notes: vec![], preview: None, apply })
}

/// The camera's flat field `V(u)` at its own size: `lit_frames` (default 16) frames of
/// the evenly lit white target (the lens's vignetting, `[world.cameras.<name>]`; the
/// centre at 70 % of the sensor's capacity) and `capped_frames` (default 8) capped, at
/// 1 ms, pixel by pixel.
///
/// Checks: the map's own relative noise (≤ 0.01), its 1st percentile (≥ 0.25: a target
/// that does not fill the view shows as a dark share of the image).
pub fn camera_flat_field(ctx: &StepContext) -> Result<StepOutcome, String> {
    let lit_frames = ctx.param(StepId::CameraFlatField, "lit_frames")?;
    let capped_frames = ctx.param(StepId::CameraFlatField, "capped_frames")?;
    let cam = twin_camera(ctx)?;
    let (w, h) = cam.size();
    let vignetting = cam.vignetting();
    let flat: Vec<f64> = (0..h).flat_map(|r| (0..w).map(move |c| radial_flat_field(vignetting, w, h, c, r))).collect();
    let shots = FlatShots {
        width_px: w,
        height_px: h,
        exposure_secs: cam.clamp_exposure(FLAT_EXPOSURE_SECS),
        electrons_at_unit_gain: FLAT_FILL_FRACTION * cam.capacity_electrons(),
        lit_frames,
        capped_frames,
        seed: ctx.step_seed(StepId::CameraFlatField),
    };
    let m = measure_camera_flat_field(&cam.sensor, &flat, &shots, ctx.threads)?;
    let gain = &m.fit.flat_field.map.image.channels[0].1;
    let mut sorted: Vec<f32> = gain.clone();
    sorted.sort_by(f32::total_cmp);
    let low = f64::from(sorted[(sorted.len() - 1) / 100]);
    let (min, max) = (f64::from(sorted[0]), f64::from(sorted[sorted.len() - 1]));
    let checks = vec![
        accuracy("camera_flat_field_noise_rel", m.fit.noise_rel_rms, "ratio", Bound::AtMost(FLAT_MAX_NOISE_REL)),
        accuracy("camera_flat_field_low_percentile_rel", low, "ratio", Bound::AtLeast(FLAT_MIN_LOW_PERCENTILE_REL)),
        accuracy("camera_flat_field_min_rel", min, "ratio", Bound::Reported),
        accuracy("camera_flat_field_max_rel", max, "ratio", Bound::Reported),
        accuracy("camera_flat_field_mean_signal_counts", m.fit.mean_signal_counts, "counts", Bound::Reported),
    ];
    let residuals = BTreeMap::from([("camera_flat_field_noise_rel".to_string(), m.fit.noise_rel_rms)]);
    let inputs = vec![format!(
        "camera-flat-field: {lit_frames} frames of the lit white target and {capped_frames} capped at {} ms of camera {} at {w} x {h}",
        shots.exposure_secs * 1e3,
        ctx.camera
    )];
    let preview = counts_preview(&cam.sensor, (w, h), &m.first_lit, format!("lit frame 0 of {lit_frames} (0 at the pedestal, 1 at the ADC's top)"));
    let table: FlatField = m.fit.flat_field;
    let name = ctx.camera.to_string();
    let apply = Box::new(move |set: &mut vilcap_scene::calibration::CalibrationSet| camera_entry(set, &name).flat_field = Some(table.clone()));
    Ok(StepOutcome { checks, residuals, inputs, notes: vec![], preview, apply })
}

/// The mean of the screen flat field `G` over the projector pixels the patch sees
/// (`patch.seen`, in the decimated projector), the map at any size that is a multiple
/// of it (each coarse pixel a block of the map's).
fn patch_gain(flat: &FlatField, patch: &ScreenPatch) -> Option<f64> {
    let (w, h) = patch.projector_px;
    let (mw, mh) = (flat.map.width_px, flat.map.height_px);
    if mw % w != 0 || mh % h != 0 || mw < w || mh < h {
        return None;
    }
    let (bx, by) = (mw / w, mh / h);
    let (mut sum, mut n) = (0.0, 0usize);
    for p in &patch.seen {
        let (x, y) = (*p as u32 % w, *p as u32 / w);
        for j in 0..by {
            for i in 0..bx {
                sum += f64::from(flat.gain_at(x * bx + i, y * by + j)?);
                n += 1;
            }
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// The projector's response per primary, the mixing `M` to this camera's RGB and the
/// black light, from uniform patches at the screen's centre (the bench's sweep:
/// auto-exposed, `frames_per_patch` (default 4) frames each, every `ramp_stride`-th
/// (default 1) drive of each primary, 21 mixtures, `black_frames` (default 32) of
/// black). Rates are divided by the patch's screen flat field `G` from the set so far;
/// without one, `G = 1` (M and the black are then at the patch's G, and the notes say
/// so). The black level is a map `G(p) · L_black` where `G` is known, else uniform.
///
/// Checks: the ramps' scatter about the monotone fit (≤ 0.002), the largest relative
/// misfit of a patch to `M ĝ + L_black` (≤ 0.005: primaries that do not add, or a
/// moving lamp).
pub fn projector_colour(ctx: &StepContext) -> Result<StepOutcome, String> {
    let shots = SweepShots {
        frames_per_patch: ctx.param(StepId::ProjectorColour, "frames_per_patch")?,
        black_frames: ctx.param(StepId::ProjectorColour, "black_frames")?,
        ramp_stride: ctx.param(StepId::ProjectorColour, "ramp_stride")?,
    };
    let ramp_samples = (vilcap_scene::calibration::DRIVE_LEVELS - 2) / shots.ramp_stride + 1;
    if ramp_samples < MIN_RAMP_SAMPLES {
        return Err(format!("`ramp_stride` = {} leaves {ramp_samples} drives per primary; the fit needs {MIN_RAMP_SAMPLES}", shots.ramp_stride));
    }
    let cam = twin_camera(ctx)?;
    let patch = ScreenPatch::new(ctx.rig, cam.index)?;
    let mut notes = Vec::new();
    let screen_flat = ctx.so_far.screen_flat_field.as_ref();
    let gain = match screen_flat.map(|f| (f, patch_gain(f, &patch))) {
        Some((_, Some(g))) => g,
        Some((f, None)) => {
            return Err(format!(
                "the set's screen flat field is {} x {}, not a multiple of the twin's projector patch grid {} x {}",
                f.map.width_px, f.map.height_px, patch.projector_px.0, patch.projector_px.1
            ))
        }
        None => {
            notes.push("no screen flat field in the calibration yet: M and the black level are at the patch's own G (not divided out); redo this step once the screen flat field is calibrated".into());
            1.0
        }
    };
    let m = measure_projector_colour(&patch, gain, &shots, ctx.step_seed(StepId::ProjectorColour))?;
    let fit = m.fit;
    let r = fit.residuals;
    let cond = condition_number(&fit.mixing.matrix());
    let black_level: BlackLevel = match screen_flat {
        Some(f) => fit.black_level_map(f).map_err(|e| e.to_string())?,
        None => fit.black_level_uniform(),
    };
    let b = fit.black_counts_per_sec_rgb;
    let checks = vec![
        accuracy("colour_response_rms_rel", r.response_rms_rel, "ratio", Bound::AtMost(COLOUR_MAX_RESPONSE_RMS_REL)),
        accuracy("colour_mixing_max_rel", r.mixing_max_rel, "ratio", Bound::AtMost(COLOUR_MAX_MIXING_REL)),
        accuracy("colour_mixing_rms_rel", r.mixing_rms_rel, "ratio", Bound::Reported),
        accuracy("colour_pooled_samples", r.pooled_samples as f64, "samples", Bound::Reported),
        accuracy("colour_mixing_condition_number", cond, "ratio", Bound::Reported),
        accuracy("colour_black_red_counts_per_sec", b[0], "counts/s", Bound::Reported),
        accuracy("colour_black_green_counts_per_sec", b[1], "counts/s", Bound::Reported),
        accuracy("colour_black_blue_counts_per_sec", b[2], "counts/s", Bound::Reported),
        accuracy("colour_frames", m.frames as f64, "frames", Bound::Reported),
    ];
    let residuals = BTreeMap::from([
        ("colour_response_rms_rel".to_string(), r.response_rms_rel),
        ("colour_mixing_max_rel".to_string(), r.mixing_max_rel),
        ("colour_mixing_rms_rel".to_string(), r.mixing_rms_rel),
    ]);
    let roi = patch.roi_px;
    let inputs = vec![format!(
        "projector-colour: {ramp_samples} drives per primary, 21 mixtures and black ({} frames per patch, {} of black; {} frames with metering and dark) on a {roi} x {roi} px patch at the screen's centre, camera {}",
        shots.frames_per_patch, shots.black_frames, m.frames, ctx.camera
    )];
    let (response, mixing) = (fit.response, fit.mixing);
    let name = ctx.camera.to_string();
    let apply = Box::new(move |set: &mut vilcap_scene::calibration::CalibrationSet| {
        set.projector_response = Some(response.clone());
        let entry = camera_entry(set, &name);
        entry.mixing = Some(mixing.clone());
        entry.black_level = Some(black_level.clone());
    });
    Ok(StepOutcome { checks, residuals, inputs, notes, preview: None, apply })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wizard::test_support::{accept, check, provenance, twin};
    use vilcap_scene::calibration::CalibrationSet;
    use vilcap_scene::LoadedRig;

    fn ctx<'a>(rig: &'a LoadedRig, attempt: u32, params: &'a toml::Table, so_far: &'a CalibrationSet) -> StepContext<'a> {
        crate::wizard::test_support::ctx(rig, attempt, 7, params, so_far)
    }

    /// Photon transfer and dark on the twin rig: tables in the set, checks passing, the
    /// set valid; a redo (attempt 1) draws other noise and passes too.
    #[test]
    fn photon_transfer_and_dark_fill_the_set_and_a_redo_differs() {
        let rig = twin();
        let params = toml::Table::new();
        let mut results = Vec::new();
        for attempt in [0, 1] {
            let mut set = CalibrationSet::new("twin", provenance());
            let empty = CalibrationSet::new("twin", provenance());
            let pt = photon_transfer(&ctx(&rig, attempt, &params, &empty)).unwrap();
            accept(&pt, &mut set);
            let dk = dark(&ctx(&rig, attempt, &params, &set.clone())).unwrap();
            accept(&dk, &mut set);
            let cam = set.camera("cam0").unwrap();
            let (p, d) = (cam.photon_transfer.clone().unwrap(), cam.dark.clone().unwrap());
            // The rig's [simulation]: 2 e/count, 6 e read noise, 20 e/s dark (10 counts/s).
            assert!((p.electrons_per_count / 2.0 - 1.0).abs() < 0.03, "{p:?}");
            assert!((p.read_noise_electrons / 6.0 - 1.0).abs() < 0.05, "{p:?}");
            assert!((d.dark_current_counts_per_sec / 10.0 - 1.0).abs() < 0.05, "{d:?}");
            assert_eq!(d.measured_exposures_secs.len(), DARK_EXPOSURES_SECS.len());
            assert!(check(&pt, "photon_transfer_levels_excluded") >= 1.0, "the top level is past the capacity");
            results.push((p, d));
        }
        assert_ne!(results[0].0, results[1].0);
        assert_ne!(results[0].1, results[1].1);
    }

    /// Intrinsics from a few views: a valid table at the rig camera's size, near the
    /// rig file's lens, with a preview of the first view; checks pass.
    #[test]
    fn intrinsics_from_few_views() {
        let rig = twin();
        let mut params = toml::Table::new();
        params.insert("views".into(), toml::Value::Integer(12));
        let mut set = CalibrationSet::new("twin", provenance());
        let out = intrinsics(&ctx(&rig, 0, &params, &set.clone())).unwrap();
        accept(&out, &mut set);
        let k = set.camera("cam0").unwrap().intrinsics.clone().unwrap();
        assert_eq!((k.image_width_px, k.image_height_px), (1024, 768));
        assert!((k.fx_px / 1100.0 - 1.0).abs() < 0.01 && (k.cx_px - 511.5).abs() < 3.0 && (k.cy_px - 383.5).abs() < 3.0, "{k:?}");
        let preview = out.preview.as_ref().unwrap();
        assert_eq!((preview.width_px, preview.height_px, preview.grey.len()), (1024, 768, 1024 * 768));
        assert!(preview.grey.iter().all(|g| (0.0..=1.0).contains(g)));
        let mut few = toml::Table::new();
        few.insert("views".into(), toml::Value::Integer(3));
        assert!(intrinsics(&ctx(&rig, 0, &few, &set)).err().unwrap().contains("views"));
    }

    /// All five with their defaults, timed (`cargo test -- --ignored --nocapture`); the
    /// flat field and intrinsics agree in size, so the whole set validates.
    #[test]
    #[ignore]
    fn all_steps_with_defaults_timed() {
        let rig = twin();
        let params = toml::Table::new();
        let mut set = CalibrationSet::new("twin", provenance());
        for (name, step) in [
            ("intrinsics", intrinsics as fn(&StepContext) -> Result<StepOutcome, String>),
            ("photon-transfer", photon_transfer),
            ("dark", dark),
            ("camera-flat-field", camera_flat_field),
            ("projector-colour", projector_colour),
        ] {
            let started = std::time::Instant::now();
            let so_far = set.clone();
            let out = step(&ctx(&rig, 0, &params, &so_far)).unwrap();
            eprintln!("{name}: {:.1} s", started.elapsed().as_secs_f64());
            for f in &out.checks {
                eprintln!("  {f}");
            }
            for n in &out.notes {
                eprintln!("  note: {n}");
            }
            accept(&out, &mut set);
        }
        let cam = set.camera("cam0").unwrap();
        assert!(cam.intrinsics.is_some() && cam.flat_field.is_some() && cam.mixing.is_some() && cam.black_level.is_some());
        assert!(set.projector_response.is_some());
    }
}
