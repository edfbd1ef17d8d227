//! The calibration suite's figures (issue #6), each on the twin, whose answer is known.
//!
//! **Intrinsics** (`calibration_views`): 50 board views through the detector into
//! `vilcap_calibrate::calibrate_intrinsics` (five plumb-bob coefficients), judged
//! against the model the twin rendered through: the focal lengths' relative error, the
//! principal point's distance, and the projection error — every pixel of an 8 px grid
//! inside the area the corners covered, its true ray (through the true model's inverse)
//! projected with the estimate — at its maximum, up to the turn of the camera frame
//! that best aligns the two (`projection_error_up_to_rotation`: a principal-point error
//! is to first order a turn of the camera, which the extrinsics absorb; the
//! principal point has its own, looser bound). The unaligned maximum and the turn are
//! reported beside it. So are the fit's own residual and that of 10 held-out views (each
//! view's pose solved with the estimated model).
//!
//! On 30 views of the 4 × 3 board the principal point's own uncertainty (OpenCV's
//! standard deviation, ≈ 0.5 px at 0.064 px corner noise) was larger than its 0.3 px
//! bound; the 6 × 5 board and 50 views bring it to ≈ 0.15 px.
//!
//! **Photon transfer**: pairs of flat fields from the reference sensor
//! (`SensorModel::reference`, 1024 × 768, 1 ms) — a dark pair and eleven levels, the top
//! one past the ADC's end so that the linear-range cut is exercised — into
//! `vilcap_calibrate::photon_transfer`, against the sensor's true K and σ_read.

use crate::bench::calibration_views::CalibrationScene;
use crate::bench::figure::{Bound, Figure, Kind};
use std::time::Instant;
use vilcap_apriltag::{GrayImage, PoseConfig, PoseSolver, TagObservation};
use vilcap_calibrate::{
    calibrate_intrinsics, pair_stats, photon_transfer, projection_error, projection_error_up_to_rotation, ImageSize, IntrinsicsFit, LensModel, PairStats, PhotonTransferConfig,
    PhotonTransferFit, MIN_CORNERS_PER_VIEW,
};
use vilcap_scene::calibration::DarkModel;
use vilcap_twin::hash::splitmix64;
use vilcap_twin::sensor::{Image, SensorModel};

pub const CALIBRATION_VIEWS: usize = 50;
pub const HELDOUT_VIEWS: usize = 10;
pub const VIEW_SEED: u64 = 1288;
/// Pitch of the pixel grid the projection error is sampled on.
pub const PROJECTION_GRID_PX: f64 = 8.0;

pub const FLAT_EXPOSURE_SECS: f64 = 1e-3;
/// Mean electrons per photosite of each light level (photo + dark); the last is past the
/// reference sensor's ADC top (≈ 9 670 e above the pedestal).
pub const FLAT_LEVELS_ELECTRONS: [f64; 11] = [50.0, 150.0, 400.0, 1000.0, 2000.0, 3500.0, 5000.0, 6500.0, 8000.0, 9000.0, 9900.0];
pub const FLAT_SEED: u64 = 1288;

#[derive(Debug, Clone, PartialEq)]
pub struct IntrinsicsCheck {
    pub views_used: usize,
    /// Views with fewer than `MIN_CORNERS_PER_VIEW` corners detected, left out.
    pub views_dropped: usize,
    pub focal_rel_error: f64,
    pub principal_point_error_px: f64,
    /// Up to the camera frame's turn (`projection_error_up_to_rotation`): judged.
    pub projection_error_max_px: f64,
    /// In the true camera frame as it stands: reported (it carries the principal point's
    /// error, which has a bound of its own).
    pub projection_error_unaligned_max_px: f64,
    /// The turn that aligns the estimated camera frame with the true one.
    pub camera_frame_turn_rad: f64,
    pub covered_image_fraction: f64,
    pub reprojection_rms_px: f64,
    pub heldout_rms_px: f64,
    /// Held-out views the solver gave no pose for.
    pub heldout_missed: usize,
    pub fit_secs: f64,
}

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Board views `0..views` of a scene, detected and fitted: what both the bench's check
/// and the wizard's intrinsics step measure.
#[derive(Debug, Clone)]
pub struct IntrinsicsMeasurement {
    pub fit: IntrinsicsFit,
    /// The views fitted (in `fit`'s per-view order) and those with fewer than
    /// `MIN_CORNERS_PER_VIEW` corners detected, left out.
    pub used_views: Vec<usize>,
    pub dropped_views: Vec<usize>,
    /// What the detector read of view 0.
    pub first_view: Option<GrayImage>,
    /// The fit alone (`calibrate_intrinsics`).
    pub fit_secs: f64,
}

pub fn measure_intrinsics(scene: &mut CalibrationScene, views: usize) -> Result<IntrinsicsMeasurement, String> {
    let truth = scene.truth().clone();
    let mut used: Vec<Vec<TagObservation>> = Vec::new();
    let (mut used_views, mut dropped_views, mut first_view) = (Vec::new(), Vec::new(), None);
    for k in 0..views {
        let (obs, gray) = scene.observe_with_image(k)?;
        if k == 0 {
            first_view = Some(gray);
        }
        if obs.len() * 4 >= MIN_CORNERS_PER_VIEW {
            used.push(obs);
            used_views.push(k);
        } else {
            dropped_views.push(k);
        }
    }
    let size = ImageSize { width_px: truth.image_width_px, height_px: truth.image_height_px };
    let started = Instant::now();
    let fit = calibrate_intrinsics(&scene.board, &used, size, LensModel::PlumbBob).map_err(|e| e.to_string())?;
    Ok(IntrinsicsMeasurement { fit, used_views, dropped_views, first_view, fit_secs: started.elapsed().as_secs_f64() })
}

pub fn intrinsics_check(views: usize, heldout: usize, seed: u64) -> Result<IntrinsicsCheck, String> {
    let mut scene = CalibrationScene::new(seed, threads())?;
    let truth = scene.truth().clone();
    let m = measure_intrinsics(&mut scene, views)?;
    let (fit, fit_secs, views_dropped) = (m.fit, m.fit_secs, m.dropped_views.len());
    let est = &fit.intrinsics;
    let focal_rel_error = (est.fx_px / truth.fx_px - 1.0).abs().max((est.fy_px / truth.fy_px - 1.0).abs());
    let principal_point_error_px = (est.cx_px - truth.cx_px).hypot(est.cy_px - truth.cy_px);
    let unaligned = projection_error(&truth, est, &fit.covered, PROJECTION_GRID_PX).map_err(|e| e.to_string())?;
    let (aligned, turn) = projection_error_up_to_rotation(&truth, est, &fit.covered, PROJECTION_GRID_PX).map_err(|e| e.to_string())?;

    let solver = PoseSolver::new(&scene.board, est, &PoseConfig::default()).map_err(|e| e.to_string())?;
    let (mut sum2, mut corners, mut heldout_missed) = (0.0, 0usize, 0usize);
    for k in views..views + heldout {
        match solver.solve(&scene.observe(k)?).map_err(|e| e.to_string())? {
            Some(p) => {
                sum2 += p.residual_rms_px.powi(2) * (4 * p.tags_used()) as f64;
                corners += 4 * p.tags_used();
            }
            None => heldout_missed += 1,
        }
    }
    Ok(IntrinsicsCheck {
        views_used: m.used_views.len(),
        views_dropped,
        focal_rel_error,
        principal_point_error_px,
        projection_error_max_px: aligned.max_px,
        projection_error_unaligned_max_px: unaligned.max_px,
        camera_frame_turn_rad: turn.angle(),
        covered_image_fraction: fit.covered.image_fraction,
        reprojection_rms_px: fit.rms_px,
        heldout_rms_px: if corners > 0 { (sum2 / corners as f64).sqrt() } else { f64::INFINITY },
        heldout_missed,
        fit_secs,
    })
}

#[derive(Debug, Clone, PartialEq)]
pub struct PhotonCheck {
    pub gain_rel_error: f64,
    pub read_noise_rel_error: f64,
    pub levels_used: usize,
    pub max_rel_residual: f64,
}

/// A pair of flat fields of `size` (width, height px) and `electrons` mean (photo +
/// dark) from `sensor` at `FLAT_EXPOSURE_SECS`.
fn flat_pair(sensor: &SensorModel, size: (u32, u32), electrons: f64, seed: u64, threads: usize) -> Result<PairStats, String> {
    let dark = sensor.dark_current_electrons_per_sec * FLAT_EXPOSURE_SECS;
    let photons_per_sec = (electrons - dark).max(0.0) / (sensor.quantum_efficiency * FLAT_EXPOSURE_SECS);
    let flat = Image::filled(size.0, size.1, photons_per_sec).map_err(|e| e.to_string())?;
    let expose = |s: u64| sensor.expose(&flat, FLAT_EXPOSURE_SECS, s, threads).map_err(|e| e.to_string());
    let (a, b) = (expose(splitmix64(seed))?, expose(splitmix64(seed ^ 0x5EED))?);
    pair_stats(&a.samples, &b.samples, sensor.saturation_counts()).map_err(|e| e.to_string())
}

/// Photon transfer of `sensor`: a dark pair and a pair at each of `levels_electrons`
/// (seeds `seed`, `seed + 1 + i`), fitted. The bench's check and the wizard's step.
pub fn measure_photon_transfer(sensor: &SensorModel, size: (u32, u32), levels_electrons: &[f64], seed: u64, threads: usize) -> Result<PhotonTransferFit, String> {
    let dark = flat_pair(sensor, size, 0.0, seed, threads)?;
    let levels = levels_electrons.iter().enumerate().map(|(i, e)| flat_pair(sensor, size, *e, seed.wrapping_add(1 + i as u64), threads)).collect::<Result<Vec<_>, _>>()?;
    photon_transfer(&dark, &levels, &PhotonTransferConfig::for_bit_depth(sensor.bit_depth)).map_err(|e| e.to_string())
}

pub fn photon_check(seed: u64) -> Result<PhotonCheck, String> {
    let sensor = SensorModel::reference();
    let fit = measure_photon_transfer(&sensor, (1024, 768), &FLAT_LEVELS_ELECTRONS, seed, threads())?;
    let truth = sensor.photon_transfer();
    Ok(PhotonCheck {
        gain_rel_error: (fit.photon_transfer.electrons_per_count / truth.electrons_per_count - 1.0).abs(),
        read_noise_rel_error: (fit.photon_transfer.read_noise_electrons / truth.read_noise_electrons - 1.0).abs(),
        levels_used: fit.levels_used.len(),
        max_rel_residual: fit.max_rel_residual,
    })
}

/// Exposures of the dark frames (capped lens).
pub const DARK_EXPOSURES_SECS: [f64; 6] = [0.001, 0.01, 0.1, 0.5, 1.0, 2.0];

#[derive(Debug, Clone, PartialEq)]
pub struct DarkCheck {
    pub dark_current_rel_error: f64,
    pub bias_error_counts: f64,
}

/// Capped frames of `size` (width, height px) from `sensor`, `frames_per_exposure` at each of
/// `exposures_secs` (frame `j` of exposure `i` seeded `seed + i + j·n`), fitted. The
/// bench's check and the wizard's step.
pub fn measure_dark(sensor: &SensorModel, size: (u32, u32), exposures_secs: &[f64], frames_per_exposure: usize, seed: u64, threads: usize) -> Result<DarkModel, String> {
    let capped = Image::filled(size.0, size.1, 0.0).map_err(|e| e.to_string())?;
    let n = exposures_secs.len();
    let levels = (0..frames_per_exposure * n)
        .map(|k| {
            let t = exposures_secs[k % n];
            let frame = sensor.expose(&capped, t, splitmix64(seed.wrapping_add(k as u64)), threads).map_err(|e| e.to_string())?;
            vilcap_calibrate::dark_level(&frame.samples, t).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    vilcap_calibrate::fit_dark(&levels, sensor.pedestal_counts).map_err(|e| e.to_string())
}

/// Dark frames of the reference sensor at every exposure, fitted; against its dark
/// current (in counts per second at its gain) and its zero bias.
pub fn dark_check(seed: u64) -> Result<DarkCheck, String> {
    let sensor = SensorModel::reference();
    let fit = measure_dark(&sensor, (1024, 768), &DARK_EXPOSURES_SECS, 1, seed, threads())?;
    let truth_counts_per_sec = sensor.dark_current_electrons_per_sec / sensor.electrons_per_count;
    Ok(DarkCheck { dark_current_rel_error: (fit.dark_current_counts_per_sec / truth_counts_per_sec - 1.0).abs(), bias_error_counts: fit.bias_counts.abs() })
}

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if !(accuracy || timing) {
        return Ok(out);
    }
    let c = intrinsics_check(CALIBRATION_VIEWS, HELDOUT_VIEWS, VIEW_SEED)?;
    if accuracy {
        let a = Kind::Accuracy;
        out.push(Figure::new("focal_rel_error", c.focal_rel_error, "ratio", Bound::AtMost(0.001), a));
        out.push(Figure::new("principal_point_error_px", c.principal_point_error_px, "px", Bound::AtMost(0.3), a));
        out.push(Figure::new("projection_error_max_px", c.projection_error_max_px, "px", Bound::AtMost(0.1), a));
        out.push(Figure::new("projection_error_unaligned_max_px", c.projection_error_unaligned_max_px, "px", Bound::Reported, a));
        out.push(Figure::new("camera_frame_turn_deg", c.camera_frame_turn_rad.to_degrees(), "deg", Bound::Reported, a));
        out.push(Figure::new("intrinsics_reprojection_rms_px", c.reprojection_rms_px, "px", Bound::Reported, a));
        out.push(Figure::new("intrinsics_heldout_rms_px", c.heldout_rms_px, "px", Bound::Reported, a));
        out.push(Figure::new("intrinsics_heldout_missed_views", c.heldout_missed as f64, "views", Bound::AtMost(0.0), a));
        out.push(Figure::new("intrinsics_views_used", c.views_used as f64, "views", Bound::Reported, a));
        out.push(Figure::new("intrinsics_covered_image_fraction", c.covered_image_fraction, "ratio", Bound::Reported, a));
        let p = photon_check(FLAT_SEED)?;
        out.push(Figure::new("gain_rel_error", p.gain_rel_error, "ratio", Bound::AtMost(0.03), a));
        out.push(Figure::new("read_noise_rel_error", p.read_noise_rel_error, "ratio", Bound::AtMost(0.03), a));
        out.push(Figure::new("photon_transfer_levels_used", p.levels_used as f64, "levels", Bound::Reported, a));
        out.push(Figure::new("photon_transfer_max_rel_residual", p.max_rel_residual, "ratio", Bound::Reported, a));
        let d = dark_check(FLAT_SEED ^ 0xDA4C)?;
        out.push(Figure::new("dark_current_rel_error", d.dark_current_rel_error, "ratio", Bound::AtMost(0.03), a));
        out.push(Figure::new("dark_bias_error_counts", d.bias_error_counts, "counts", Bound::Reported, a));
    }
    out.extend(crate::bench::calibration_flat::figures(accuracy, timing)?);
    out.extend(crate::bench::calibration_kinematics::figures(accuracy, timing)?);
    out.extend(crate::bench::calibration_registration::figures(accuracy, timing)?);
    out.extend(crate::bench::calibration_colour::figures(accuracy, timing)?);
    out.extend(crate::bench::calibration_chart::figures(accuracy)?);
    out.extend(crate::bench::calibration_screen::figures(accuracy, timing)?);
    out.extend(crate::bench::calibration_sphere::figures(accuracy, timing)?);
    out.extend(crate::bench::calibration_chain::figures(accuracy, timing)?);
    if timing {
        out.push(Figure::new("intrinsics_fit_secs", c.fit_secs, "s", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}
