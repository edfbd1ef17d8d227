//! Projector colour (issue #6) on the twin rig (calibration/twin/rig.toml): what a real
//! rig does, measured through the twin's projector and a camera's sensor, fitted by
//! `vilcap_calibrate::fit_projector_colour`, judged against the twin's true calibration.
//!
//! The path: the rig's `[world]` as the near-field renderer's world at the dry run's
//! projector decimation (1/4 per axis; uniform frames are unchanged by it), its screen
//! radiance for each uniform drive frame (`PreparedRig::screen_radiance`: the rig file's
//! response with its knee, its mixing, black light, flare and screen spreading, all
//! switched on as the rig file has them). A camera looks at a patch of the screen at its
//! centre: a 32 × 32 pixel region of interest, each pixel seeing one of the 8 × 8 coarse
//! projector pixels there (so the screen's texture is in the patch), `V = 1`, a mono
//! sensor behind each of three colour filters, `κ` = the rig's `white_signal` electrons
//! per second per unit of screen radiance. Each exposure goes through the rig camera's
//! sensor model (`[simulation]`: shot, dark and read noise, 12-bit quantisation, the
//! pedestal, the full well). Exposures come from a ladder of doubling steps up to the
//! camera's 2 s, chosen per patch by auto-exposure (the longest that keeps the brightest
//! channel's mean under 70 % of the well and nothing saturated), sweeping from bright to
//! dark; capped frames at each step used give the dark signal subtracted. Rates are
//! divided by the patch's mean screen flat field `G` (the flat-field calibration's
//! table, here the truth's), so `M` is at `G = 1` like the truth's.
//!
//! Shown: black (`BLACK_FRAMES`), every drive `k/255` of each primary alone
//! (`FRAMES_PER_PATCH` each), and the seven mixtures of primaries at three drives. Not in
//! the path: the lamp's warm-up and drift (the sweep is minutes long; the witness card
//! tracks the lamp in a capture), vignetting (the patch is at the image centre).
//!
//! Figures: `colour_rel_error`, the largest relative error of the fitted table against
//! the true one over every drive whose true light is 0.1–1 of its maximum, per primary
//! (and `…_quadratic`, the seed's per-channel quadratic fitted to the same samples);
//! `colour_request_rms`, requests with level values uniform in 0.1–1 per primary, as the
//! camera light the fitted model says they are, inverted through the fitted `g⁻¹ M⁻¹`
//! to drives and shown by the true `M g`, the relative RMS error per channel;
//! `colour_mixing_error`, the largest entry difference after scaling both matrices so
//! that `M · 1` has unit green; `black_level_error_fs`, the largest channel error of the
//! black light at `G = 1` as a share of the true full-white green.

use std::time::Instant;

use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use crate::bench::figure::{Bound, Figure, Kind};
use vilcap_calibrate::{drives_for_camera_light, fit_projector_colour, ColourFit, ColourSweep, PatchMeasurement};
use vilcap_scene::calibration::{Channel, DRIVE_LEVELS};
use vilcap_scene::LoadedRig;
use vilcap_twin::hash::splitmix64;
use vilcap_twin::rig::{DriveFrame, PreparedRig, TruthOptions};
use vilcap_twin::sensor::{Image, SensorModel};

pub const DECIMATION: u32 = 4;
/// Camera pixels per coarse projector pixel, per axis, and coarse pixels per patch side.
pub const CAMERA_PX_PER_PROJECTOR_PX: u32 = 4;
pub const PATCH_PROJECTOR_PX: u32 = 8;
pub const FRAMES_PER_PATCH: usize = 4;
pub const BLACK_FRAMES: usize = 32;
pub const DARK_FRAMES: usize = 8;
pub const WELL_FILL: f64 = 0.7;
pub const EXPOSURE_LADDER_MIN_SECS: f64 = 1e-4;
pub const REQUESTS: usize = 4000;
pub const SEED: u64 = 0xC010_0125;

const CHANNELS: [Channel; 3] = [Channel::Red, Channel::Green, Channel::Blue];

/// The twin camera looking at the patch at the screen's centre: the rig's world as the
/// renderer's, the camera's sensor, the projector pixels each ROI pixel sees, and the
/// camera's exposure ladder. No noise is drawn yet.
pub struct ScreenPatch {
    pub rig: PreparedRig,
    pub sensor: SensorModel,
    /// Electrons per second per unit of screen radiance.
    pub kappa: f64,
    /// Per ROI pixel (row-major, `roi_px` per side), the projector pixel it sees, an index
    /// into the decimated projector (`projector_px`).
    pub seen: Vec<usize>,
    pub roi_px: u32,
    /// The decimated projector's size (`rig.footprints()`).
    pub projector_px: (u32, u32),
    ladder_secs: Vec<f64>,
}

impl ScreenPatch {
    /// Camera `camera` (an index into the rig's `[[cameras]]`) of a rig with `[world]`
    /// and `[simulation]`.
    pub fn new(loaded: &LoadedRig, camera: usize) -> Result<ScreenPatch, String> {
        let world = loaded.world.as_ref().ok_or_else(|| format!("rig {}: no [world], nothing for the twin to render", loaded.rig.name))?;
        let spec = loaded.rig.cameras.get(camera).ok_or_else(|| format!("rig {}: no camera {camera}", loaded.rig.name))?;
        let physics = loaded.rig.simulation.clone().ok_or_else(|| format!("rig {}: no [simulation], no sensor for the twin", loaded.rig.name))?;
        let sensor = vilcap_twin::devices::TwinCameraConfig::from_rig(spec, &physics, camera, 0)?.sensor;
        let rig_world = crate::twin_world::rig_world(&loaded.rig, world, DECIMATION).map_err(|e| e.to_string())?;
        let rig = PreparedRig::new(rig_world).map_err(|e| e.to_string())?;
        let fp = rig.footprints();
        let (w, h) = (fp.width_px, fp.height_px);
        let (x0, y0) = (w / 2 - PATCH_PROJECTOR_PX / 2, h / 2 - PATCH_PROJECTOR_PX / 2);
        let roi = CAMERA_PX_PER_PROJECTOR_PX * PATCH_PROJECTOR_PX;
        let seen: Vec<usize> =
            (0..roi * roi).map(|i| ((y0 + (i / roi) / CAMERA_PX_PER_PROJECTOR_PX) * w + x0 + (i % roi) / CAMERA_PX_PER_PROJECTOR_PX) as usize).collect();
        let (t_max, mut ladder_secs) = (spec.exposure_max_secs, vec![EXPOSURE_LADDER_MIN_SECS.max(spec.exposure_min_secs)]);
        while let Some(t) = ladder_secs.last().map(|t| t * 2.0).filter(|t| *t <= t_max) {
            ladder_secs.push(t);
        }
        Ok(ScreenPatch { rig, sensor, kappa: physics.white_signal_electrons_per_sec, seen, roi_px: roi, projector_px: (w, h), ladder_secs })
    }
}

impl ScreenPatch {
    /// One frame of the patch under a uniform `drive`, green channel, exposed to fill
    /// about half the well at its brightest (the wizard's live preview before it
    /// measures): its samples, `roi_px` per side.
    pub fn look(&self, drive: [f64; 3], seed: u64) -> Result<Vec<u16>, String> {
        let screen = self.rig.screen_radiance(&DriveFrame::Uniform(drive)).map_err(|e| e.to_string())?;
        let rates: Vec<f64> = self.seen.iter().map(|p| screen.radiance_rel[*p][1] * self.kappa).collect();
        let brightest = rates.iter().copied().fold(0.0f64, f64::max);
        let t = self.ladder_secs.iter().rev().find(|t| brightest * **t <= 0.5 * self.sensor.full_well_electrons).or(self.ladder_secs.first()).copied().unwrap_or(EXPOSURE_LADDER_MIN_SECS);
        let image = Image::new(self.roi_px, self.roi_px, rates).map_err(|e| e.to_string())?;
        Ok(self.sensor.expose(&image, t, seed, 1).map_err(|e| e.to_string())?.samples)
    }
}

/// What the sweep shows: frames per patch, black frames, and the stride of each
/// primary's ramp (1: every drive `k/255`; `k` from 255 down by the stride).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepShots {
    pub frames_per_patch: usize,
    pub black_frames: usize,
    pub ramp_stride: usize,
}

/// The bench's sweep.
pub const BENCH_SHOTS: SweepShots = SweepShots { frames_per_patch: FRAMES_PER_PATCH, black_frames: BLACK_FRAMES, ramp_stride: 1 };

/// The sweep's camera: the patch, the mean screen flat field `G` over the ROI, the dark
/// signal per ladder step (measured when first used), the noise.
struct ScreenCamera<'a> {
    patch: &'a ScreenPatch,
    gain: f64,
    /// Mean dark counts above the pedestal per ladder step, measured when first used.
    dark_counts: Vec<Option<f64>>,
    seed: u64,
    frames: usize,
}

impl ScreenCamera<'_> {
    fn roi_px(&self) -> u32 {
        self.patch.roi_px
    }

    fn next_seed(&mut self) -> u64 {
        self.seed = splitmix64(self.seed);
        self.seed
    }

    fn expose(&mut self, rates_e_per_sec: &[f64], exposure_secs: f64) -> Result<Vec<u16>, String> {
        let n = self.roi_px();
        let image = Image::new(n, n, rates_e_per_sec.to_vec()).map_err(|e| e.to_string())?;
        let seed = self.next_seed();
        self.frames += 1;
        Ok(self.patch.sensor.expose(&image, exposure_secs, seed, 1).map_err(|e| e.to_string())?.samples)
    }

    fn dark(&mut self, step: usize) -> Result<f64, String> {
        if let Some(d) = self.dark_counts[step] {
            return Ok(d);
        }
        let zeros = vec![0.0; (self.roi_px() * self.roi_px()) as usize];
        let mut sum = 0.0;
        for _ in 0..DARK_FRAMES {
            sum += mean(&self.expose(&zeros, self.patch.ladder_secs[step])?) - self.patch.sensor.pedestal_counts;
        }
        let d = sum / DARK_FRAMES as f64;
        self.dark_counts[step] = Some(d);
        Ok(d)
    }

    /// Photo-electron rates per camera channel over the ROI for a uniform drive.
    fn rates(&self, drive: [f64; 3]) -> Result<[Vec<f64>; 3], String> {
        let screen = self.patch.rig.screen_radiance(&DriveFrame::Uniform(drive)).map_err(|e| e.to_string())?;
        Ok([0, 1, 2].map(|c| self.patch.seen.iter().map(|p| screen.radiance_rel[*p][c] * self.patch.kappa).collect()))
    }

    /// One patch: auto-exposure from ladder step `step` (updated), then `frames` frames.
    fn measure(&mut self, drive: [f64; 3], frames: usize, step: &mut usize) -> Result<PatchMeasurement, String> {
        let rates = self.rates(drive)?;
        let (sensor, ladder) = (&self.patch.sensor, &self.patch.ladder_secs);
        let well = sensor.full_well_electrons;
        let k = sensor.effective_electrons_per_count();
        let top = sensor.saturation_counts();
        // Metering: one frame per channel at the current step, stepping until it fits.
        loop {
            let t = ladder[*step];
            let mut brightest = 0.0f64;
            let mut saturated = false;
            for r in &rates {
                let z = self.expose(r, t)?;
                saturated |= z.iter().any(|v| *v >= top);
                brightest = brightest.max((mean(&z) - sensor.pedestal_counts) * k);
            }
            if (saturated || brightest > 0.9 * well) && *step > 0 {
                *step -= 1;
            } else if !saturated && brightest * 2.0 < WELL_FILL * well && *step + 1 < ladder.len() {
                *step += 1;
            } else {
                break;
            }
        }
        let t = ladder[*step];
        let dark = self.dark(*step)?;
        let mut counts = [0.0; 3];
        let mut variance = [0.0; 3];
        for c in 0..3 {
            let mut sum = 0.0;
            for _ in 0..frames {
                let z = self.expose(&rates[c], t)?;
                if z.iter().any(|v| *v >= top) {
                    return Err(format!("drive {drive:?}: saturated at {t} s after auto-exposure"));
                }
                sum += mean(&z) - sensor.pedestal_counts;
            }
            let above_pedestal = sum / frames as f64;
            // Photon transfer: shot (signal and dark), read noise and quantisation.
            let pixel_var_counts = (above_pedestal.max(0.0) * k + sensor.read_noise_electrons.powi(2)) / (k * k) + 1.0 / 12.0;
            let samples = (frames * rates[c].len()) as f64;
            counts[c] = (above_pedestal - dark) / t / self.gain;
            variance[c] = pixel_var_counts / samples / (t * t * self.gain * self.gain);
        }
        Ok(PatchMeasurement { drive_rgb: drive, counts_per_sec_rgb: counts, variance_rgb: variance })
    }
}

/// A colour sweep measured and fitted.
#[derive(Debug, Clone)]
pub struct ColourMeasurement {
    pub fit: ColourFit,
    /// Camera frames taken (metering, dark and measurement).
    pub frames: usize,
}

/// The sweep (module doc) through `patch`, rates divided by `gain` (the patch's mean
/// screen flat field `G`; 1 where it is not known), its noise from `seed`, fitted by
/// `fit_projector_colour`. The bench's check and the wizard's step.
pub fn measure_projector_colour(patch: &ScreenPatch, gain: f64, shots: &SweepShots, seed: u64) -> Result<ColourMeasurement, String> {
    if gain.is_nan() || gain <= 0.0 {
        return Err("the patch at the screen's centre is not lit".into());
    }
    if shots.frames_per_patch == 0 || shots.black_frames == 0 || shots.ramp_stride == 0 {
        return Err(format!("{shots:?}: frames and the ramp's stride are at least 1"));
    }
    let steps = patch.ladder_secs.len();
    let mut camera = ScreenCamera { patch, gain, dark_counts: vec![None; steps], seed, frames: 0 };
    // Bright to dark, so the auto-exposure walks one way.
    let mut step = 0;
    let mut mixes = Vec::new();
    for level in [1.0, 0.75, 0.5] {
        for bits in 1..8u32 {
            mixes.push(camera.measure([0, 1, 2].map(|c| if bits & (1 << c) != 0 { level } else { 0.0 }), shots.frames_per_patch, &mut step)?);
        }
    }
    let mut ramps: [Vec<PatchMeasurement>; 3] = Default::default();
    for (c, ramp) in ramps.iter_mut().enumerate() {
        step = 0;
        for k in (1..DRIVE_LEVELS).rev().step_by(shots.ramp_stride) {
            let mut d = [0.0; 3];
            d[c] = k as f64 / (DRIVE_LEVELS - 1) as f64;
            ramp.push(camera.measure(d, shots.frames_per_patch, &mut step)?);
        }
    }
    let black = camera.measure([0.0; 3], shots.black_frames, &mut step)?;
    let fit = fit_projector_colour(&ColourSweep { black, ramps, mixes }).map_err(|e| e.to_string())?;
    Ok(ColourMeasurement { fit, frames: camera.frames })
}

fn mean(z: &[u16]) -> f64 {
    z.iter().map(|v| f64::from(*v)).sum::<f64>() / z.len().max(1) as f64
}

#[derive(Debug, Clone, PartialEq)]
pub struct ColourCheck {
    pub rel_error: f64,
    pub rel_error_quadratic: f64,
    pub request_rms: f64,
    pub mixing_error: f64,
    pub black_error_fs: f64,
    pub black_rel_error: f64,
    pub mixing_scale_rel_error: f64,
    pub additivity_max_rel: f64,
    pub frames: usize,
    pub secs: f64,
}

pub fn colour_check(seed: u64) -> Result<ColourCheck, String> {
    let started = Instant::now();
    let loaded = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    let patch = ScreenPatch::new(&loaded, 0)?;
    let truth = patch
        .rig
        .true_calibration(&TruthOptions {
            rig_name: loaded.rig.name.clone(),
            counts_per_sec_per_radiance_rel: patch.kappa / patch.sensor.effective_electrons_per_count(),
            ..Default::default()
        })
        .map_err(|e| e.to_string())?;
    let (w, seen, roi) = (patch.projector_px.0, &patch.seen, patch.roi_px);
    let flat = truth.screen_flat_field.as_ref().ok_or("the twin's truth has no screen flat field")?;
    let g_at = |p: usize| flat.gain_at(p as u32 % w, p as u32 / w).map_or(0.0, f64::from);
    let gain = seen.iter().map(|p| g_at(*p)).sum::<f64>() / seen.len() as f64;
    let ColourMeasurement { fit, frames } = measure_projector_colour(&patch, gain, &BENCH_SHOTS, seed)?;

    let true_response = truth.projector_response.as_ref().ok_or("the twin's truth has no projector response")?;
    let true_cam = truth.cameras.first().ok_or("the twin's truth has no camera")?;
    let m_true = true_cam.mixing.as_ref().ok_or("the twin's truth has no mixing")?.camera_from_projector;
    let black_map = true_cam.black_level.as_ref().ok_or("the twin's truth has no black level")?;
    let centre = seen[seen.len() / 2 + roi as usize / 2];
    let (cx, cy) = (centre as u32 % w, centre as u32 / w);
    let black_true = black_map.counts_per_sec_rgb_at(cx, cy).ok_or("the truth's black map misses the patch")?.map(|b| b / g_at(centre));
    judge(&fit, true_response, &m_true, black_true, seed, frames, started)
}

fn judge(
    fit: &ColourFit,
    true_response: &vilcap_scene::calibration::ProjectorResponse,
    m_true: &[[f64; 3]; 3],
    black_true: [f64; 3],
    seed: u64,
    frames: usize,
    started: Instant,
) -> Result<ColourCheck, String> {
    let (mut rel_error, mut rel_error_quadratic) = (0.0f64, 0.0f64);
    for (c, ch) in CHANNELS.into_iter().enumerate() {
        let (t, f) = (true_response.table(ch), fit.response.table(ch));
        let (t0, t1) = (t[0], t[DRIVE_LEVELS - 1]);
        for k in 0..DRIVE_LEVELS {
            let want = (t[k] - t0) / (t1 - t0);
            if (0.1..=1.0).contains(&want) {
                rel_error = rel_error.max((f[k] / want - 1.0).abs());
                rel_error_quadratic = rel_error_quadratic.max((fit.quadratic.level(c, k as f64 / 255.0) / want - 1.0).abs());
            }
        }
    }
    let m_fit = &fit.mixing.camera_from_projector;
    let shown = |drive: [f64; 3]| {
        let g = [0, 1, 2].map(|c| true_response.forward(CHANNELS[c], drive[c]) - true_response.table(CHANNELS[c])[0]);
        [0, 1, 2].map(|r| (0..3).map(|c| m_true[r][c] * g[c]).sum::<f64>())
    };
    let (mut sum2, mut n, mut state) = (0.0, 0usize, seed ^ 0x5EED);
    let mut uniform = || {
        state = splitmix64(state);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..REQUESTS {
        let q: [f64; 3] = std::array::from_fn(|_| 0.1 + 0.9 * uniform());
        let want = [0, 1, 2].map(|r| (0..3).map(|c| m_fit[r][c] * q[c]).sum::<f64>());
        let drives = drives_for_camera_light(&fit.mixing, &fit.response, want).map_err(|e| e.to_string())?;
        let got = shown(drives.drive_rgb);
        for r in 0..3 {
            sum2 += (got[r] / want[r] - 1.0).powi(2);
            n += 1;
        }
    }
    let green = |m: &[[f64; 3]; 3]| m[1].iter().sum::<f64>();
    let (gf, gt) = (green(m_fit), green(m_true));
    let mixing_error = vilcap_calibrate::unit_green_matrix_error(m_fit, m_true);
    let b = fit.black_counts_per_sec_rgb;
    let black_error_fs = (0..3).map(|c| (b[c] - black_true[c]).abs()).fold(0.0, f64::max) / gt;
    let black_rel_error = (0..3).map(|c| (b[c] / black_true[c] - 1.0).abs()).fold(0.0, f64::max);
    Ok(ColourCheck {
        rel_error,
        rel_error_quadratic,
        request_rms: (sum2 / n.max(1) as f64).sqrt(),
        mixing_error,
        black_error_fs,
        black_rel_error,
        mixing_scale_rel_error: (gf / gt - 1.0).abs(),
        additivity_max_rel: fit.residuals.mixing_max_rel,
        frames,
        secs: started.elapsed().as_secs_f64(),
    })
}

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if !(accuracy || timing) {
        return Ok(out);
    }
    let c = colour_check(SEED)?;
    if accuracy {
        let a = Kind::Accuracy;
        out.push(Figure::new("colour_rel_error", c.rel_error, "ratio", Bound::AtMost(0.01), a));
        out.push(Figure::new("colour_rel_error_quadratic", c.rel_error_quadratic, "ratio", Bound::Reported, a));
        out.push(Figure::new("colour_request_rms", c.request_rms, "ratio", Bound::AtMost(0.01), a));
        out.push(Figure::new("colour_mixing_error", c.mixing_error, "ratio", Bound::AtMost(0.01), a));
        out.push(Figure::new("black_level_error_fs", c.black_error_fs, "ratio", Bound::AtMost(0.001), a));
        out.push(Figure::new("black_level_rel_error", c.black_rel_error, "ratio", Bound::Reported, a));
        out.push(Figure::new("colour_mixing_scale_rel_error", c.mixing_scale_rel_error, "ratio", Bound::Reported, a));
        out.push(Figure::new("colour_additivity_max_rel", c.additivity_max_rel, "ratio", Bound::Reported, a));
        out.push(Figure::new("colour_frames", c.frames as f64, "frames", Bound::Reported, a));
    }
    if timing {
        out.push(Figure::new("colour_calibration_secs", c.secs, "s", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}
