//! The pose image `H` against the rig-ideal render (image-formation.md, HDR levels,
//! Multiplexing, Three references): a capture with the true calibration must match the
//! object lit by the screen radiance the plan intended, to within its noise.
//!
//! The rig is the lab default with the projector at 256 × 192 (same field of view and
//! pose; the compositor runs at that size, so nothing is box-filtered) and one close-up
//! camera where the lab's cam0 stands, with a long lens (about 2.7 × 10⁴ object pixels).
//! The probe is the built-in sky (`default_sky_probe`, R_env = I), seen by the cameras
//! through the twin rig's colour transform `C` (`CAMERA_FROM_PROBE`, in the truth the
//! compositor is given, so the screen shows `S_l C Λ`); at the bench's pose
//! its sun is off the screen, so the screen shows the smooth sky and nothing clips. A
//! second, reported case turns the probe so the sun's centre is straight ahead on the
//! screen: its 3 × 10⁴ is above the top level's 10³, and the clipping shows in the bias.
//!
//! The capture, all regions per level: for every level `L` that shows anything
//! (`level_occupancy`), the frame with every region at `L` composed on the CPU
//! (`compose_frame`) and shown by the twin's screen; `N_b` black frames. Each frame is
//! rendered once through one pose cache and exposed on the twin's reference sensor per
//! camera channel (a mono sensor behind each channel: photon, dark and read noise,
//! quantisation), its exposure the longest (≤ `MAX_EXPOSURE_SECS`) that keeps the
//! brightest compared pixel's mean at `FULL_WELL_FILL` of the full well. Rates
//! `a_j = K (z − pedestal) / Δt_j`, weights `w_L = 10^L` and `−Σ_L 10^L / N_b` on each
//! black frame (`Σw = 0`, so the black light and the dark current cancel), and
//! `H = Σ_j w_j a_j / κ` in the renderer's radiance units: `S_l` is in those units
//! (the truth at one count/s per unit), so `Σ_L 10^L (L_s,L − L_black) = S_l · C · value`,
//! the intended radiance that `ScreenRadiance::intended` renders.
//!
//! Predicted noise per pixel: `σ_H² = Σ_j w_j² (κ X_j Δt_j + I_dark Δt_j + σ_read² +
//! K²/12) / (κ Δt_j)²` (X_j the frame's rendered radiance). Compared: every channel of
//! every pixel whose centre sees the object and whose ideal value is above
//! `MIN_IDEAL_OF_MEAN` of the mean.
//!
//! Figures: `pose_h_error_over_noise = √(Σ (H − I)² / Σ σ_H²)` over the compared samples
//! (RMS error over RMS predicted σ; ≈ 1 when the only error is the predicted noise),
//! flare and spreading off (≤ 1.2); the same with the lab's flare and screen spreading
//! on while the compositor still assumes them off (`…_lab_light`, reported); and
//! `pose_h_bias_rel = √(Σ (H₀ − I)² / Σ I²)` with `H₀` from noise-free frames (exact
//! mean rates: the drive's quantisation, the split's residual and any clipping remain),
//! flare and spreading off (and `…_lab_light`, `…_sun`, reported). On a 90° corner
//! screen, the same capture with the walls dark to each other (`…_corner`, reported:
//! the compositor's world) and with the walls lighting each other at path depth 2
//! (`…_corner_walls`, reported: light the compositor does not know, a bias of the
//! order of the walls' share). `capture.rs` holds one capture and its comparison.

mod capture;

use nalgebra::{Isometry3, Point3, Rotation3, Vector3};
use vilcap_illumination::compose::{
    compose_frame, level_occupancy, pixel_probe_value, white_region_scales, ComposeSetup, FramePose, ProbeMips, ScreenPixels,
};
use vilcap_illumination::levels::LevelRange;
use vilcap_scene::probe::{default_sky_probe, PrefilteredProbe, ProceduralSky, SkyParameters};
use vilcap_twin::rig::{DriveFrame, LightPaths, PreparedRig, RigRenderOptions, RigWorld, TruthOptions};

use crate::bench::figure::{Bound, Figure, Kind};
use crate::bench::illumination::LEVELS;
use crate::bench::illumination_rig::{REGIONS, SKY_WIDTH_PX};
pub use capture::Judged;
use capture::{capture, compared_samples};

pub const ERROR_OVER_NOISE_BOUND: f64 = 1.2;
/// The pool: at least this many compared samples.
pub const MIN_COMPARED: usize = 10_000;
/// `κ`: electrons per second per unit of rendered radiance.
pub const KAPPA_E_PER_S: f64 = 2.0e6;
pub const MAX_EXPOSURE_SECS: f64 = 0.2;
pub const FULL_WELL_FILL: f64 = 0.8;
/// A compared sample's ideal value is at least this share of the mean over the object.
pub const MIN_IDEAL_OF_MEAN: f64 = 0.05;
/// Black frames: `⌈10 (Σw)² / ‖w‖²⌉` (image-formation.md), within these.
pub const BLACK_FRAMES: (usize, usize) = (2, 16);
pub const SEED: u64 = 0x706F_7365;
/// The cameras' RGB per unit of the probe's (the twin rig's `camera_from_probe_rel`):
/// the compositor shows `S_l C Λ`, so the capture is judged against that.
pub const CAMERA_FROM_PROBE: [[f64; 3]; 3] = [[0.82, 0.15, 0.03], [0.07, 0.86, 0.07], [0.02, 0.16, 0.82]];

/// The sizes a measurement runs at (the bench's, or a test's tiny one).
#[derive(Debug, Clone, Copy)]
pub struct PoseScene {
    pub projector_px: (u32, u32),
    pub camera_px: u32,
    pub camera_focal_px: f64,
}

impl PoseScene {
    pub const BENCH: PoseScene = PoseScene { projector_px: (256, 192), camera_px: 200, camera_focal_px: 2350.0 };
}

const CAMERA_EYE_M: [f64; 3] = [0.35, 0.92, -0.25];
/// Inside the 90° corner (the lab camera's place is behind its +x wall).
const CORNER_CAMERA_EYE_M: [f64; 3] = [0.15, 0.5, -0.2];

/// The screen a measurement runs on: the lab's flat one, or a 90° corner of two
/// 0.7 × 0.91 m walls whose fold is 1.1 m from the object, its walls lighting each
/// other (path depth 2) or not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScreenKind {
    Flat,
    Corner { walls_light_each_other: bool },
}

fn world(scene: &PoseScene, lab_light: bool, screen: ScreenKind) -> Result<RigWorld, String> {
    let mut world = RigWorld::default();
    world.projector = RigWorld::default_projector(scene.projector_px.0, scene.projector_px.1).map_err(|e| e.to_string())?;
    world.camera_from_probe = CAMERA_FROM_PROBE;
    let eye = match screen {
        ScreenKind::Flat => CAMERA_EYE_M,
        ScreenKind::Corner { walls_light_each_other } => {
            world.screen = vilcap_twin::rig::ScreenConfig::corner(0.7, 0.91, 1.1, std::f64::consts::FRAC_PI_2);
            world.light_paths = LightPaths { corner_interreflection: walls_light_each_other, path_depth: if walls_light_each_other { 2 } else { 1 }, ..LightPaths::default() };
            CORNER_CAMERA_EYE_M
        }
    };
    // Off: the screen is exactly G M g(v) + black. On: the lab default's flare and spreading.
    world.projector.flare.enabled = lab_light;
    world.screen.spreading.enabled = lab_light;
    let fov_y_rad = 2.0 * (0.5 * f64::from(scene.camera_px) / scene.camera_focal_px).atan();
    world.cameras = vec![RigWorld::default_camera("pose", scene.camera_px, scene.camera_px, fov_y_rad, eye).map_err(|e| e.to_string())?];
    Ok(world)
}

/// What the compositor believes: the twin's true calibration (flare and spreading
/// are not in it), as `illumination_rig::lab_composer_inputs` builds it.
struct Compositor {
    /// `C` from the truth.
    colour: vilcap_scene::calibration::ColourTransform,
    screen: ScreenPixels,
    setup: ComposeSetup,
    scales: Vec<f64>,
    pose: FramePose,
}

fn compositor(rig: &PreparedRig, range: LevelRange, probe_from_board: &Rotation3<f64>) -> Result<Compositor, String> {
    let truth = rig.true_calibration(&TruthOptions { counts_per_sec_per_radiance_rel: 1.0, ..Default::default() }).map_err(|e| e.to_string())?;
    let geometry = truth.screen.as_ref().ok_or("the twin's truth has no screen")?;
    let response = truth.projector_response.as_ref().ok_or("the twin's truth has no projector response")?;
    let mixing = truth.cameras.first().and_then(|c| c.mixing.clone()).ok_or("the twin's truth has no mixing")?;
    let colour = truth.cameras.first().and_then(|c| c.colour.clone()).ok_or("the twin's truth has no colour transform")?;
    let screen = ScreenPixels::from_calibration(geometry, truth.screen_flat_field.as_ref(), REGIONS).map_err(|e| e.to_string())?;
    let scales = white_region_scales(&screen, &mixing, response, Some(&colour)).map_err(|e| e.to_string())?;
    let setup = ComposeSetup::new(&mixing, response, Some(&colour), &scales, range).map_err(|e| e.to_string())?;
    let o = rig.world().object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m);
    let pose = FramePose::new(&Isometry3::identity(), Point3::from(o), probe_from_board);
    Ok(Compositor { colour, screen, setup, scales, pose })
}

#[derive(Debug, Clone, PartialEq)]
pub struct PoseH {
    pub flat: Judged,
    /// Flare and spreading on (when asked for).
    pub lab_light: Option<Judged>,
    pub compared: usize,
    pub levels_shown: usize,
    pub black_frames: usize,
    pub clipped_or_out_of_gamut: u64,
}

/// What one screen's captures share: the rig (the compositor's: no flare, spreading
/// or walls' light), the composed frames of the levels shown, the rig-ideal image of
/// the intended radiance and the compared samples.
struct Prepared {
    rig: PreparedRig,
    drives: Vec<(f64, DriveFrame)>,
    ideal: vilcap_twin::rig::RigImage,
    samples: Vec<(usize, usize)>,
    black_frames: usize,
    levels_shown: usize,
    clipped_or_out_of_gamut: u64,
}

fn prepare(scene: &PoseScene, mips: &ProbeMips, probe_from_board: &Rotation3<f64>, screen: ScreenKind) -> Result<Prepared, String> {
    let range = LevelRange::new(LEVELS.0, LEVELS.1).map_err(|e| e.to_string())?;
    let plain = match screen {
        ScreenKind::Flat => ScreenKind::Flat,
        ScreenKind::Corner { .. } => ScreenKind::Corner { walls_light_each_other: false },
    };
    let rig = PreparedRig::new(world(scene, false, plain)?).map_err(|e| e.to_string())?;
    let c = compositor(&rig, range, probe_from_board)?;
    let occupancy = level_occupancy(&c.screen, &c.setup, &c.pose, mips, None).map_err(|e| e.to_string())?;
    let counts = &occupancy.counts;
    let clipped_or_out_of_gamut = counts.clipped.iter().chain(&counts.out_of_gamut).sum::<u64>();
    let shown_levels: Vec<i32> = (range.min..=range.max).filter(|&l| (0..c.setup.regions.len()).any(|r| !occupancy.is_empty(r, (l - range.min) as usize))).collect();
    if shown_levels.is_empty() {
        return Err("pose H: the probe shows nothing on the screen".into());
    }
    let (w, h) = (c.screen.width, c.screen.height);
    let mut drives = Vec::new();
    for &level in &shown_levels {
        let frame = compose_frame(&c.screen, &c.setup, &c.pose, mips, None, &vec![Some(level); c.setup.regions.len()]).map_err(|e| e.to_string())?;
        let drive_rgb = frame.rgb.chunks_exact(3).map(|p| [0, 1, 2].map(|k| f64::from(p[k]) / 255.0)).collect();
        drives.push((10f64.powi(level), DriveFrame::Image { width_px: w, height_px: h, drive_rgb }));
    }
    // Rig-ideal: S_l · C · value on every pixel that shows the probe.
    let m = &c.colour.camera_from_probe;
    let intended = (0..(w * h) as usize)
        .map(|i| {
            pixel_probe_value(i, &c.screen, &c.pose, mips, None).map_or([0.0; 3], |v| {
                let v = v.map(|x| f64::from(x).max(0.0));
                let s = c.scales[c.screen.region[i] as usize];
                [0, 1, 2].map(|r| s * (m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2]))
            })
        })
        .collect();
    let cache = rig.prepare_pose(0, &Isometry3::identity(), &RigRenderOptions::dry_run()).map_err(|e| e.to_string())?;
    let ideal = cache.render_frame(&rig.intended_radiance(intended).map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
    drop(cache);
    let samples = compared_samples(&ideal);
    if samples.len() < MIN_COMPARED {
        return Err(format!("pose H: {} compared samples, fewer than {MIN_COMPARED}", samples.len()));
    }
    let sum_w: f64 = drives.iter().map(|d| d.0).sum();
    let norm2: f64 = drives.iter().map(|d| d.0 * d.0).sum();
    let black_frames = ((10.0 * sum_w * sum_w / norm2).ceil() as usize).clamp(BLACK_FRAMES.0, BLACK_FRAMES.1);
    Ok(Prepared { rig, drives, ideal, samples, black_frames, levels_shown: shown_levels.len(), clipped_or_out_of_gamut })
}

impl Prepared {
    /// The prepared frames shown on `rig` (its own light paths), judged against the ideal.
    fn capture_on(&self, rig: &PreparedRig, site: &str) -> Result<Judged, String> {
        let cache = rig.prepare_pose(0, &Isometry3::identity(), &RigRenderOptions::dry_run()).map_err(|e| e.to_string())?;
        capture(rig, &cache, &self.drives, self.black_frames, &self.ideal, &self.samples, site)
    }
}

/// The capture of `mips` at the board's identity pose (probe turned by
/// `probe_from_board`), flare and spreading off, and with `lab_light` again with them on.
pub fn measure(scene: &PoseScene, mips: &ProbeMips, probe_from_board: &Rotation3<f64>, lab_light: bool) -> Result<PoseH, String> {
    let p = prepare(scene, mips, probe_from_board, ScreenKind::Flat)?;
    let flat = p.capture_on(&p.rig, "pose-h")?;
    let lab_light = if lab_light {
        // The same drive frames on the lab's screen; the ideal is the same intended light.
        let lab_rig = PreparedRig::new(world(scene, true, ScreenKind::Flat)?).map_err(|e| e.to_string())?;
        Some(p.capture_on(&lab_rig, "pose-h-lab-light")?)
    } else {
        None
    };
    Ok(PoseH { flat, lab_light, compared: p.samples.len(), levels_shown: p.levels_shown, black_frames: p.black_frames, clipped_or_out_of_gamut: p.clipped_or_out_of_gamut })
}

/// The corner screen's captures: without the walls' light on each other (what the
/// compositor assumes), and with it (path depth 2, which it does not know).
#[derive(Debug, Clone, PartialEq)]
pub struct CornerH {
    pub walls_dark: Judged,
    pub walls_lit: Judged,
    pub compared: usize,
}

pub fn measure_corner(scene: &PoseScene, mips: &ProbeMips, probe_from_board: &Rotation3<f64>) -> Result<CornerH, String> {
    let p = prepare(scene, mips, probe_from_board, ScreenKind::Corner { walls_light_each_other: true })?;
    let walls_dark = p.capture_on(&p.rig, "pose-h-corner")?;
    let lit_rig = PreparedRig::new(world(scene, false, ScreenKind::Corner { walls_light_each_other: true })?).map_err(|e| e.to_string())?;
    let walls_lit = p.capture_on(&lit_rig, "pose-h-corner-walls")?;
    Ok(CornerH { walls_dark, walls_lit, compared: p.samples.len() })
}

pub fn figures() -> Result<Vec<Figure>, String> {
    let start = std::time::Instant::now();
    let sky = default_sky_probe(SKY_WIDTH_PX).map_err(|e| e.to_string())?;
    let mips = ProbeMips::from_prefiltered(&PrefilteredProbe::new(&sky));
    let m = measure(&PoseScene::BENCH, &mips, &Rotation3::identity(), true)?;
    let lab = m.lab_light.ok_or("pose H: the lab-light capture is missing")?;
    // The sun straight ahead: board +y (toward the screen's centre) onto its direction.
    let sun = ProceduralSky::new(SkyParameters::default()).map_err(|e| e.to_string())?.sun_direction();
    let turn = Rotation3::rotation_between(&Vector3::y(), &Vector3::from(sun)).ok_or("pose H: no turn onto the sun")?;
    let s = measure(&PoseScene::BENCH, &mips, &turn, false)?;
    let corner = measure_corner(&PoseScene::BENCH, &mips, &Rotation3::identity())?;
    let r = |name: &str, value: f64, unit: &str| Figure::new(name, value, unit, Bound::Reported, Kind::Accuracy);
    Ok(vec![
        Figure::new("pose_h_error_over_noise", m.flat.error_over_noise, "ratio", Bound::AtMost(ERROR_OVER_NOISE_BOUND), Kind::Accuracy),
        r("pose_h_error_over_noise_lab_light", lab.error_over_noise, "ratio"),
        r("pose_h_bias_rel", m.flat.bias_rel, "ratio"),
        r("pose_h_bias_over_noise", m.flat.bias_over_noise, "ratio"),
        r("pose_h_bias_rel_lab_light", lab.bias_rel, "ratio"),
        r("pose_h_bias_over_noise_lab_light", lab.bias_over_noise, "ratio"),
        r("pose_h_compared_samples", m.compared as f64, "samples"),
        r("pose_h_levels_shown", m.levels_shown as f64, "levels"),
        r("pose_h_black_frames", m.black_frames as f64, "frames"),
        r("pose_h_clipped_values", m.clipped_or_out_of_gamut as f64, "values"),
        r("pose_h_error_over_noise_sun", s.flat.error_over_noise, "ratio"),
        r("pose_h_bias_rel_sun", s.flat.bias_rel, "ratio"),
        r("pose_h_clipped_values_sun", s.clipped_or_out_of_gamut as f64, "values"),
        r("pose_h_error_over_noise_corner", corner.walls_dark.error_over_noise, "ratio"),
        r("pose_h_bias_rel_corner", corner.walls_dark.bias_rel, "ratio"),
        r("pose_h_error_over_noise_corner_walls", corner.walls_lit.error_over_noise, "ratio"),
        r("pose_h_bias_rel_corner_walls", corner.walls_lit.bias_rel, "ratio"),
        r("pose_h_secs", start.elapsed().as_secs_f64(), "s"),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_scene::probe::LatLongProbe;

    /// A constant near-white probe (in every pixel's gamut, split over several levels) on a
    /// tiny rig: the noise-free capture is the rig-ideal image to the split's
    /// quantisation, and the noisy one's error is its predicted noise.
    #[test]
    fn a_constant_probe_captured_matches_the_rig_ideal_render_within_its_noise() {
        let scene = PoseScene { projector_px: (128, 96), camera_px: 120, camera_focal_px: 1410.0 };
        let probe = LatLongProbe::constant(64, 32, [4.1, 3.7, 4.6]).expect("probe");
        let m = measure(&scene, &ProbeMips::from_prefiltered(&PrefilteredProbe::new(&probe)), &Rotation3::identity(), true).expect("measured");
        assert_eq!(m.clipped_or_out_of_gamut, 0);
        // Levels 1 and 0 hold the value, -1 and -2 the residual carried down.
        assert!(m.levels_shown >= 2, "{m:?}");
        assert!(m.compared >= MIN_COMPARED, "{m:?}");
        assert!(m.flat.bias_rel < 5e-3, "{m:?}");
        assert!((0.9..=1.1).contains(&m.flat.error_over_noise), "{m:?}");
        // The compositor does not know the flare and spreading: they show as error.
        let lab = m.lab_light.expect("lab light measured");
        assert!(lab.bias_rel > 2.0 * m.flat.bias_rel, "{m:?}");
    }

    /// On a corner screen the compositor's capture is the rig-ideal image as on the flat
    /// one; the walls lighting each other add light it does not know of (a bias).
    #[test]
    fn a_corner_screen_captures_its_ideal_and_the_walls_light_shows_as_bias() {
        let scene = PoseScene { projector_px: (128, 96), camera_px: 120, camera_focal_px: 1410.0 };
        let probe = LatLongProbe::constant(64, 32, [4.1, 3.7, 4.6]).expect("probe");
        let c = measure_corner(&scene, &ProbeMips::from_prefiltered(&PrefilteredProbe::new(&probe)), &Rotation3::identity()).expect("measured");
        assert!(c.compared >= MIN_COMPARED, "{c:?}");
        assert!(c.walls_dark.bias_rel < 5e-3, "{c:?}");
        assert!((0.9..=1.1).contains(&c.walls_dark.error_over_noise), "{c:?}");
        assert!(c.walls_lit.bias_rel > 0.02, "the walls' light is a few per cent or more: {c:?}");
    }
}
