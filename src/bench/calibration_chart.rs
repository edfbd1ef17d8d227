//! The camera-from-probe transform `C` (issue #6) on the twin rig: the colour chart
//! (`vilcap_calibrate::ColourChart::classic`, the ColorChecker's 24 colours on a 2 × 2
//! tag mount) held 0.5 m before the rig's camera, tilted a little, under the lab's
//! reference lamp (white in probe RGB, so a patch of probe colour `v` looks `C v` to the
//! camera, `C` the rig's `[world] camera_from_probe_rel`; the chart's black body and the
//! tags' paper are grey, so they look `C · g`).
//!
//! The camera is the rig's mono camera behind each of three colour filters (as the
//! projector-colour step has it): per filter, the chart's print is rendered through the
//! lens (`vilcap_twin::target`: exact footprints, PSF, vignetting), `frames` exposures
//! and `capped` dark frames go through the sensor (shot, dark and read noise, the ADC),
//! and the signal is the lit mean less the capped mean per pixel, per second, divided
//! by the camera's flat field. The chart is found from its tags in the green frame
//! (detector, corners, the board pose with the camera's intrinsics), each patch read
//! over its central half, and `C` fitted (`vilcap_calibrate::fit_chart`).
//!
//! Figures: `colour_transform_error`, the largest entry difference between the fitted
//! and the true `C` after normalising both so that `C · 1` has unit green (bound 0.01,
//! as the mixing's); `colour_transform_fit_rms_rel`, the fit's own relative residual
//! over the patches (reported); `colour_transform_saturated_samples` (lit samples at the
//! ADC's top, none) and `colour_transform_brightest_fill` (the brightest pixel's mean
//! signal as a share of the camera's capacity, ≤ 0.9: the well clips before the ADC's
//! top on the twin's sensor).

use crate::bench::calibration_views::BoardCameraModel;
use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use crate::bench::figure::{Bound, Figure, Kind};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use vilcap_api::{ClockTime, Frame};
use vilcap_apriltag::twin_board::{board_texture, WHITE_REFLECTANCE};
use vilcap_apriltag::{frame_to_gray, tag_observations, CornerRefinement, Detector, DetectorConfig};
use vilcap_calibrate::{unit_green_matrix_error, fit_chart, measure_chart, ChartFit, ChartImages, ColourChart};
use vilcap_scene::calibration::CameraIntrinsics;
use vilcap_twin::hash::splitmix64;
use vilcap_twin::sensor::{FrameStamp, Image};
use vilcap_twin::target::{render_target, LensMap, TargetRenderOptions, TargetShot, TargetTexture};

/// The chart's centre from the camera, metres, and its tilts about its x and y axes.
pub const CHART_DISTANCE_M: f64 = 0.5;
pub const CHART_TILT_X_DEG: f64 = 12.0;
pub const CHART_TILT_Y_DEG: f64 = -8.0;
pub const EXPOSURE_SECS: f64 = 0.01;
/// The tags' white paper at the image centre, as a share of the camera's capacity.
pub const WHITE_FRACTION: f64 = 0.7;
pub const LIT_FRAMES: usize = 4;
pub const CAPPED_FRAMES: usize = 4;
pub const SEED: u64 = 0xC4A2_7001;

/// The chart's print as the camera sees it through each colour filter: grey (paper,
/// tags, the black body) as `C · g`, patch `i` as `C v_i`.
pub fn chart_textures(chart: &ColourChart, camera_from_probe: &[[f64; 3]; 3]) -> Result<[TargetTexture; 3], String> {
    let base = board_texture(&chart.board).map_err(|e| e.to_string())?;
    let black = vilcap_apriltag::twin_board::BLACK_REFLECTANCE;
    let apply = |v: [f64; 3], c: usize| (0..3).map(|k| camera_from_probe[c][k] * v[k]).sum::<f64>();
    let textures = [0, 1, 2].map(|c| {
        let mut t = base.clone();
        let row_sum: f64 = camera_from_probe[c].iter().sum();
        for j in 0..t.height_texels {
            for i in 0..t.width_texels {
                let (x, y) = (t.origin_m[0] + (f64::from(i) + 0.5) * t.texel_size_m, t.origin_m[1] + (f64::from(j) + 0.5) * t.texel_size_m);
                let k = (j * t.width_texels + i) as usize;
                t.reflectance[k] = match (chart.patch_at_m(x, y), chart.on_body_m(x, y)) {
                    (Some(p), _) => apply(chart.reference_probe_rgb[p], c),
                    (None, true) => black * row_sum,
                    (None, false) => t.reflectance[k] * row_sum,
                };
            }
        }
        t.background_reflectance *= row_sum;
        t
    });
    for (c, t) in textures.iter().enumerate() {
        t.validate().map_err(|e| format!("the chart's print through filter {c}: {e} (a `camera_from_probe_rel` row that sums past 1 / 0.85 makes paper brighter than white)"))?;
    }
    Ok(textures)
}

/// `camera_from_chart` of the figure: the chart's centre `CHART_DISTANCE_M` ahead, tilted.
pub fn chart_pose(chart: &ColourChart) -> Isometry3<f64> {
    let [w, h] = chart.board.extent_m();
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), CHART_TILT_X_DEG.to_radians()) * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), CHART_TILT_Y_DEG.to_radians());
    Isometry3::from_parts(Translation3::new(0.0, 0.0, CHART_DISTANCE_M), r) * Isometry3::translation(-w / 2.0, -h / 2.0, 0.0)
}

/// The chart before a camera: what it renders through, per filter.
pub struct ChartScene {
    pub chart: ColourChart,
    pub model: BoardCameraModel,
    pub camera_from_chart: Isometry3<f64>,
    lens: LensMap,
    textures: [TargetTexture; 3],
}

/// A chart's shots: per filter the signal per pixel (counts/s, dark removed), and the
/// first green frame (what the tags are found in, and the preview).
pub struct ChartShots {
    pub rates_rgb: [Vec<f64>; 3],
    pub green_frame: Frame,
    /// Lit samples at the ADC's top code (none should be).
    pub saturated: usize,
    /// The brightest pixel's mean lit signal over all filters, as a share of the camera's
    /// capacity (the full well or the ADC's range, whichever is less): the well clips
    /// below the ADC's top on the twin's sensors, so this is what says nothing clipped.
    pub brightest_fill_fraction: f64,
    pub frames: usize,
}

impl ChartScene {
    pub fn new(model: BoardCameraModel, chart: ColourChart, camera_from_probe: &[[f64; 3]; 3]) -> Result<ChartScene, String> {
        let lens = LensMap::new(&model.intrinsics).map_err(|e| e.to_string())?;
        let textures = chart_textures(&chart, camera_from_probe)?;
        let camera_from_chart = chart_pose(&chart);
        Ok(ChartScene { chart, model, camera_from_chart, lens, textures })
    }

    /// `lit` and `capped` frames per filter; frame `k` of filter `c` is seeded from
    /// `seed`, `c` and `k`.
    pub fn shoot(&self, lit: usize, capped: usize, seed: u64, threads: usize) -> Result<ChartShots, String> {
        if lit == 0 || capped == 0 {
            return Err(format!("{lit} lit and {capped} capped frames: the chart needs at least one of each"));
        }
        let m = &self.model;
        let (w, h) = (m.intrinsics.image_width_px, m.intrinsics.image_height_px);
        let n = w as usize * h as usize;
        let shot = |k: u64| TargetShot {
            sensor: m.sensor.clone(),
            exposure_secs: m.exposure_secs,
            white_photons_per_sec: m.white_photons_per_sec,
            vignetting_at_corner: m.vignetting_at_corner,
            seed: splitmix64(seed ^ k),
            threads,
        };
        let render = TargetRenderOptions { psf_sigma_px: m.psf_sigma_px, threads };
        let top = m.sensor.saturation_counts();
        let capped_image = Image::filled(w, h, 0.0).map_err(|e| e.to_string())?;
        let (mut saturated, mut green_frame, mut brightest_counts) = (0usize, None, 0.0f64);
        let mut rates_rgb: [Vec<f64>; 3] = Default::default();
        for (c, texture) in self.textures.iter().enumerate() {
            let reflectance = render_target(&m.intrinsics, &self.lens, &self.camera_from_chart, texture, &render).map_err(|e| e.to_string())?;
            let irradiance = shot(0).irradiance(&reflectance).map_err(|e| e.to_string())?;
            let mut lit_sum = vec![0.0f64; n];
            for k in 0..lit {
                let tag = ((c as u64) << 32) | k as u64;
                let raw = m.sensor.expose(&irradiance, m.exposure_secs, shot(tag).seed, threads).map_err(|e| e.to_string())?;
                saturated += raw.samples.iter().filter(|s| **s >= top).count();
                for (acc, s) in lit_sum.iter_mut().zip(&raw.samples) {
                    *acc += f64::from(*s);
                }
                if c == 1 && k == 0 {
                    let stamp = FrameStamp { camera: "chart".into(), sequence_number: 0, exposure_start: ClockTime::ZERO, received: ClockTime::ZERO, device_timestamp_secs: None };
                    green_frame = Some(m.sensor.to_frame(&raw, stamp).map_err(|e| e.to_string())?);
                }
            }
            let mut dark_sum = vec![0.0f64; n];
            for k in 0..capped {
                let tag = (1 << 40) | ((c as u64) << 32) | k as u64;
                let raw = m.sensor.expose(&capped_image, m.exposure_secs, shot(tag).seed, threads).map_err(|e| e.to_string())?;
                for (acc, s) in dark_sum.iter_mut().zip(&raw.samples) {
                    *acc += f64::from(*s);
                }
            }
            brightest_counts = lit_sum.iter().map(|l| l / lit as f64 - m.sensor.pedestal_counts).fold(brightest_counts, f64::max);
            rates_rgb[c] = lit_sum.iter().zip(&dark_sum).map(|(l, d)| (l / lit as f64 - d / capped as f64) / m.exposure_secs).collect();
        }
        let green_frame = green_frame.ok_or("no green frame was taken")?;
        let brightest_fill_fraction = brightest_counts * m.sensor.effective_electrons_per_count() / m.sensor.capacity_electrons();
        Ok(ChartShots { rates_rgb, green_frame, saturated, brightest_fill_fraction, frames: 3 * (lit + capped) })
    }
}

/// `C` from the chart's shots: the tags found in the green frame, the signal divided by
/// `flat` (the camera's `V` per pixel, row-major; `None`: not divided), the patches read
/// through `intrinsics` (the camera's calibration).
pub fn measure_colour_transform(chart: &ColourChart, shots: &ChartShots, intrinsics: &CameraIntrinsics, flat: Option<&[f64]>, threads: usize) -> Result<ChartFit, String> {
    let gray = frame_to_gray(&shots.green_frame).map_err(|e| e.to_string())?;
    let config = DetectorConfig { quad_decimate: 1.0, refine_edges: true, nthreads: threads.clamp(1, 256) as u32, ..DetectorConfig::default() };
    let mut detector = Detector::new(&config).map_err(|e| e.to_string())?;
    let detections = detector.detect(&gray).map_err(|e| e.to_string())?;
    let cells_per_side = chart.board.tag_size_m / chart.board.cell_size_m().map_err(|e| e.to_string())?;
    let observations = tag_observations(&detections, &gray, &CornerRefinement::default(), cells_per_side).map_err(|e| e.to_string())?;
    let n = shots.rates_rgb[0].len();
    let divided: Vec<Vec<f64>> = match flat {
        Some(v) if v.len() != n => return Err(format!("the camera flat field has {} pixels, the chart's images {n}", v.len())),
        Some(v) => shots.rates_rgb.iter().map(|r| r.iter().zip(v).map(|(s, g)| if *g > 0.0 { s / g } else { f64::NAN }).collect()).collect(),
        None => shots.rates_rgb.to_vec(),
    };
    let images = ChartImages { width_px: intrinsics.image_width_px, height_px: intrinsics.image_height_px, rgb: [&divided[0], &divided[1], &divided[2]] };
    let measurement = measure_chart(chart, intrinsics, &observations, &images).map_err(|e| e.to_string())?;
    fit_chart(chart, measurement).map_err(|e| e.to_string())
}

/// The figure's run on the twin rig: its camera, its true `C`, the true flat field and
/// intrinsics (the chart step alone is judged).
#[derive(Debug, Clone)]
pub struct ChartCheck {
    pub colour_transform_error: f64,
    pub fit_rms_rel: f64,
    pub saturated: usize,
    pub brightest_fill_fraction: f64,
}

/// The brightest pixel's fill above which a chart shot may have clipped (the noise of a
/// pixel at 90 % reaches the well in a few σ).
pub const MAX_FILL_FRACTION: f64 = 0.9;

pub fn chart_check(seed: u64) -> Result<ChartCheck, String> {
    let rig = vilcap_scene::LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    let world = rig.world.as_ref().ok_or("the twin rig has no [world]")?;
    let truth = world.spec.camera_from_probe_rel;
    let camera = rig.rig.cameras.first().ok_or("the twin rig has no camera")?.name.clone();
    let model = BoardCameraModel::from_rig(&rig, &camera, EXPOSURE_SECS, WHITE_REFLECTANCE, WHITE_FRACTION)?;
    let flat: Vec<f64> = {
        let (w, h) = (model.intrinsics.image_width_px, model.intrinsics.image_height_px);
        (0..w * h).map(|k| vilcap_twin::sensor::radial_flat_field(model.vignetting_at_corner, w, h, k % w, k / w)).collect()
    };
    let intrinsics = model.intrinsics.clone();
    let scene = ChartScene::new(model, ColourChart::classic(), &truth)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let shots = scene.shoot(LIT_FRAMES, CAPPED_FRAMES, seed, threads)?;
    let fit = measure_colour_transform(&scene.chart, &shots, &intrinsics, Some(&flat), threads)?;
    Ok(ChartCheck {
        colour_transform_error: unit_green_matrix_error(&fit.fit.transform.camera_from_probe, &truth),
        fit_rms_rel: fit.fit.rms_rel,
        saturated: shots.saturated,
        brightest_fill_fraction: shots.brightest_fill_fraction,
    })
}

pub fn figures(accuracy: bool) -> Result<Vec<Figure>, String> {
    if !accuracy {
        return Ok(Vec::new());
    }
    let c = chart_check(SEED)?;
    let a = Kind::Accuracy;
    Ok(vec![
        Figure::new("colour_transform_error", c.colour_transform_error, "ratio", Bound::AtMost(0.01), a),
        Figure::new("colour_transform_fit_rms_rel", c.fit_rms_rel, "ratio", Bound::Reported, a),
        Figure::new("colour_transform_saturated_samples", c.saturated as f64, "samples", Bound::AtMost(0.0), a),
        Figure::new("colour_transform_brightest_fill", c.brightest_fill_fraction, "ratio", Bound::AtMost(MAX_FILL_FRACTION), a),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chart on the twin rig gives `C` within the figure's bound; a chart read as
    /// if `C` were the identity would not (the rig's `C` is far from it).
    #[test]
    fn the_chart_recovers_the_twin_rigs_colour_transform() {
        let c = chart_check(SEED).unwrap();
        assert!(c.colour_transform_error < 0.01, "{c:?}");
        assert!(c.fit_rms_rel < 0.01, "{c:?}");
        assert_eq!(c.saturated, 0);
        assert!(c.brightest_fill_fraction > 0.5 && c.brightest_fill_fraction < MAX_FILL_FRACTION, "{c:?}");
        let rig = vilcap_scene::LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap();
        let truth = rig.world.unwrap().spec.camera_from_probe_rel;
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(unit_green_matrix_error(&identity, &truth) > 0.05, "the twin rig's C should be far from the identity");
    }
}
