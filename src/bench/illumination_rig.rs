//! The illumination bench's rig: the twin's lab default (1024 × 768 projector, its true
//! calibration), with flare and screen spreading off so the screen is exactly
//! `G M g(v) + black`; and the measurements on it.

use std::time::Instant;

use nalgebra::{Isometry3, Point3, Rotation3, Vector3};
use vilcap_illumination::compose::{
    compose_frame, max_error_steps, white_region_scales, ComposeSetup, FramePose, ProbeMips, RegionGrid, ScreenPixels,
};
use vilcap_illumination::levels::LevelRange;
use vilcap_projector::compose::GpuComposer;
use vilcap_projector::{AdapterChoice, HeadlessConfig};
use vilcap_scene::calibration::{ProjectorResponse, ScreenGeometry};
use vilcap_scene::probe::{default_sky_probe, LatLongProbe, PrefilteredProbe};
use vilcap_twin::rig::{DriveFrame, PreparedRig, RigWorld, TruthOptions};

/// Multiplexing regions of the bench's screen.
pub const REGIONS: RegionGrid = RegionGrid { columns: 4, rows: 3 };
/// The sky's lat-long width.
pub const SKY_WIDTH_PX: usize = 1024;

pub struct LabCompose {
    pub rig: PreparedRig,
    pub screen_geometry: ScreenGeometry,
    pub screen: ScreenPixels,
    pub setup: ComposeSetup,
    pub response: ProjectorResponse,
    pub pose: FramePose,
    pub object_point_world_m: Point3<f64>,
    pub scales: Vec<f64>,
}

pub fn lab_composer_inputs(range: LevelRange) -> Result<LabCompose, String> {
    let mut world = RigWorld::default();
    world.screen.spreading.enabled = false;
    world.projector.flare.enabled = false;
    let object_point_board_m = world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m);
    let rig = PreparedRig::new(world).map_err(|e| e.to_string())?;
    let truth = rig.true_calibration(&TruthOptions { counts_per_sec_per_radiance_rel: 1.0, ..Default::default() }).map_err(|e| e.to_string())?;
    let screen_geometry = truth.screen.clone().ok_or("the twin's truth has no screen")?;
    let response = truth.projector_response.clone().ok_or("the twin's truth has no projector response")?;
    let mixing = truth.cameras.first().and_then(|c| c.mixing.clone()).ok_or("the twin's truth has no mixing")?;
    let screen = ScreenPixels::from_calibration(&screen_geometry, truth.screen_flat_field.as_ref(), REGIONS).map_err(|e| e.to_string())?;
    let scales = white_region_scales(&screen, &mixing, &response, None).map_err(|e| e.to_string())?;
    let setup = ComposeSetup::new(&mixing, &response, None, &scales, range).map_err(|e| e.to_string())?;
    let board = Isometry3::identity();
    let o = Point3::from(object_point_board_m);
    let pose = FramePose::new(&board, o, &Rotation3::identity());
    Ok(LabCompose { rig, screen_geometry, screen, setup, response, pose, object_point_world_m: board * o, scales })
}

fn gpu(lab: &LabCompose, mips: &ProbeMips) -> Result<GpuComposer, String> {
    let config = HeadlessConfig::new("bench-compose", lab.screen.width, lab.screen.height).with_adapter(AdapterChoice::Software);
    let mut composer = GpuComposer::open(&config, &lab.screen, &lab.setup).map_err(|e| format!("compose on the software GPU: {e}"))?;
    composer.set_probe(mips).map_err(|e| e.to_string())?;
    Ok(composer)
}

fn sky_mips() -> Result<ProbeMips, String> {
    let sky = default_sky_probe(SKY_WIDTH_PX).map_err(|e| e.to_string())?;
    Ok(ProbeMips::from_prefiltered(&PrefilteredProbe::new(&sky)))
}

fn every_level(lab: &LabCompose) -> impl Iterator<Item = Vec<Option<i32>>> + '_ {
    (lab.setup.range.min..=lab.setup.range.max).map(|l| vec![Some(l); lab.setup.regions.len()])
}

/// The sky composed at every level on the GPU and on the CPU, with a window mask.
pub fn compose_gpu_vs_cpu_steps(lab: &LabCompose) -> Result<f64, String> {
    let mips = sky_mips()?;
    let mut composer = gpu(lab, &mips)?;
    // A mask with a hole, so masked pixels are compared too.
    let (w, h) = (lab.screen.width, lab.screen.height);
    let mask: Vec<u8> = (0..w * h).map(|i| u8::from(!((i % w) > w / 3 && (i % w) < w / 2 && (i / w) > h / 4 && (i / w) < h / 2))).collect();
    composer.set_mask(Some(&mask)).map_err(|e| e.to_string())?;
    // A turned pose, so the sun and the horizon cross the screen.
    let board = Isometry3::from_parts(nalgebra::Translation3::new(0.0, 0.0, 0.02), nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.2));
    let pose = FramePose::new(&board, lab.object_point_world_m, &Rotation3::from_axis_angle(&Vector3::x_axis(), -1.2));
    let mut gpu_frames = Vec::new();
    let mut cpu_frames = Vec::new();
    for levels in every_level(lab) {
        gpu_frames.push(composer.compose_rgb(&pose, &levels).map_err(|e| e.to_string())?);
        cpu_frames.push(compose_frame(&lab.screen, &lab.setup, &pose, &mips, Some(&mask), &levels).map_err(|e| e.to_string())?.rgb);
    }
    if cpu_frames.iter().flatten().all(|v| *v == 0) {
        return Err("the composed sky is black: nothing to compare".into());
    }
    Ok(max_error_steps(&lab.setup, &gpu_frames, &cpu_frames))
}

fn drive_frame(rgb: &[u8], w: u32, h: u32) -> DriveFrame {
    DriveFrame::Image { width_px: w, height_px: h, drive_rgb: rgb.chunks_exact(3).map(|p| [0, 1, 2].map(|c| f64::from(p[c]) / 255.0)).collect() }
}

/// A constant probe composed on the GPU, shown by the twin's screen, black frame
/// subtracted, levels summed: against `S_l · Λ` per pixel, the worst relative error
/// over the pixels that show it.
pub fn screen_radiance_rel_error(lab: &LabCompose) -> Result<f64, String> {
    // Near white, so it is in the gamut of every pixel (the mixing is far from
    // diagonal), and above 1 so it is split over several levels.
    let value = [4.1f32, 3.7, 4.6];
    let probe = LatLongProbe::constant(64, 32, value).map_err(|e| e.to_string())?;
    let mips = ProbeMips::from_prefiltered(&PrefilteredProbe::new(&probe));
    let mut composer = gpu(lab, &mips)?;
    let (w, h) = (lab.screen.width, lab.screen.height);
    let black = lab.rig.screen_radiance(&DriveFrame::Uniform([0.0; 3])).map_err(|e| e.to_string())?;
    let mut shown = vec![[0f64; 3]; (w * h) as usize];
    for (li, levels) in every_level(lab).enumerate() {
        let rgb = composer.compose_rgb(&lab.pose, &levels).map_err(|e| e.to_string())?;
        if li == 0 {
            let cpu = compose_frame(&lab.screen, &lab.setup, &lab.pose, &mips, None, &levels).map_err(|e| e.to_string())?;
            if cpu.counts.out_of_gamut.iter().chain(&cpu.counts.clipped).any(|n| *n > 0) {
                return Err(format!("the constant probe is not showable everywhere: {:?}", cpu.counts));
            }
        }
        let radiance = lab.rig.screen_radiance(&drive_frame(&rgb, w, h)).map_err(|e| e.to_string())?;
        let scale = 10f64.powi(lab.setup.range.min + li as i32);
        for (i, s) in shown.iter_mut().enumerate() {
            for c in 0..3 {
                s[c] += scale * (radiance.radiance_rel[i][c] - black.radiance_rel[i][c]);
            }
        }
    }
    let mut worst = 0f64;
    let mut compared = 0usize;
    for (i, s) in shown.iter().enumerate() {
        if !(lab.screen.gain[i] > 0.0) {
            continue;
        }
        let scale = lab.scales[lab.screen.region[i] as usize];
        for c in 0..3 {
            let want = scale * f64::from(value[c]);
            worst = worst.max((s[c] - want).abs() / want);
        }
        compared += 1;
    }
    if compared < (w * h / 2) as usize {
        return Err(format!("only {compared} projector pixels light the screen"));
    }
    Ok(worst)
}

/// One hot texel of a lat-long probe, in the direction of a chosen screen point: the
/// angle between its direction and the shown light's centroid direction.
pub fn hot_direction_error_deg(lab: &LabCompose) -> Result<f64, String> {
    let (pw, ph) = (1024usize, 512usize);
    let o = lab.object_point_world_m;
    let target = lab.screen_geometry.screen_point_m(nalgebra::Point2::new(611.0, 287.0)).ok_or("pixel (611, 287) misses the screen")?;
    let d = (target - o).normalize();
    let (u, v) = vilcap_scene::probe::uv_from_direction([d.x, d.y, d.z]).ok_or("no direction")?;
    let (row, col) = ((v * ph as f64) as usize, (u * pw as f64) as usize);
    let hot = vilcap_scene::probe::texel_direction(row, col, pw, ph);
    let mut rgb = vec![[0f32; 3]; pw * ph];
    rgb[row * pw + col] = [500.0; 3];
    let probe = LatLongProbe::new(pw, ph, rgb).map_err(|e| e.to_string())?;
    let mips = ProbeMips::from_prefiltered(&PrefilteredProbe::new(&probe));
    let mut centroid = Vector3::zeros();
    for levels in every_level(lab) {
        let level = levels[0].unwrap_or(0);
        let frame = compose_frame(&lab.screen, &lab.setup, &lab.pose, &mips, None, &levels).map_err(|e| e.to_string())?;
        for (i, px) in frame.rgb.chunks_exact(3).enumerate() {
            if px[1] == 0 {
                continue;
            }
            let shown = 10f64.powi(level) * f64::from(lab.setup.showable.value(1, px[1])) * f64::from(lab.screen.gain[i]);
            let s = lab.screen.point_m[i];
            let r = (Vector3::new(f64::from(s[0]), f64::from(s[1]), f64::from(s[2])) - o.coords).normalize();
            centroid += r * shown;
        }
    }
    if !(centroid.norm() > 0.0) {
        return Err("the hot texel lit no projector pixel".into());
    }
    Ok(centroid.normalize().dot(&Vector3::from(hot)).clamp(-1.0, 1.0).acos().to_degrees())
}

/// Composing on the software GPU, 1024 × 768, dispatch to done (milliseconds).
#[derive(Debug, Clone, Copy)]
pub struct ComposeTiming {
    /// Per frame over whole poses as a capture composes them: each pose's frames, one
    /// per level with all regions showing it, the first of them running the pose pass.
    pub per_frame_ms: f64,
    /// A pose's first frame (pose pass and frame pass).
    pub first_frame_of_pose_ms: f64,
    /// A later frame of the same pose, every region at one level (a copy of the pose
    /// pass's drives for that level).
    pub later_frame_ms: f64,
    /// A later frame with the regions at different levels (the frame pass).
    pub mixed_levels_frame_ms: f64,
}

/// `poses` distinct poses (the board turned a little each time), each composed at every
/// level once, after one untimed frame (shader compilation and first-use costs).
pub fn compose_timing(lab: &LabCompose, poses: u32) -> Result<ComposeTiming, String> {
    let mips = sky_mips()?;
    let mut composer = gpu(lab, &mips)?;
    let pose_at = |k: u32| {
        let mut pose = lab.pose;
        // A turn of k · 0.01 rad about the probe's z: a new pose, the same work.
        let (c, s) = ((0.01 * f64::from(k + 1)).cos() as f32, (0.01 * f64::from(k + 1)).sin() as f32);
        let m = lab.pose.probe_from_world;
        for j in 0..3 {
            pose.probe_from_world[0][j] = c * m[0][j] - s * m[1][j];
            pose.probe_from_world[1][j] = s * m[0][j] + c * m[1][j];
        }
        pose
    };
    let levels: Vec<Vec<Option<i32>>> = every_level(lab).collect();
    let run = |composer: &mut GpuComposer, pose: &FramePose, levels: &[Option<i32>]| -> Result<f64, String> {
        let start = Instant::now();
        composer.compose(pose, levels).map_err(|e| e.to_string())?;
        composer.wait().map_err(|e| e.to_string())?;
        Ok(start.elapsed().as_secs_f64() * 1e3)
    };
    run(&mut composer, &lab.pose, &levels[0])?;
    let (mut total, mut first, mut later, mut frames) = (0.0, 0.0, 0.0, 0u32);
    for k in 0..poses {
        let pose = pose_at(k);
        for (li, l) in levels.iter().enumerate() {
            let ms = run(&mut composer, &pose, l)?;
            total += ms;
            frames += 1;
            if li == 0 {
                first += ms;
            } else {
                later += ms;
            }
        }
    }
    // Regions at different levels, each frame of the last pose.
    let last = pose_at(poses.saturating_sub(1));
    let count = lab.setup.range.count();
    let mut mixed = 0.0;
    for k in 0..count {
        let l: Vec<Option<i32>> = (0..lab.setup.regions.len()).map(|r| Some(lab.setup.range.min + ((k + r) % count) as i32)).collect();
        mixed += run(&mut composer, &last, &l)?;
    }
    let poses = f64::from(poses.max(1));
    Ok(ComposeTiming {
        per_frame_ms: total / f64::from(frames.max(1)),
        first_frame_of_pose_ms: first / poses,
        later_frame_ms: later / (poses * (levels.len().max(2) - 1) as f64),
        mixed_levels_frame_ms: mixed / count.max(1) as f64,
    })
}

/// Raw 12-bit frames through the pose accumulator (linearise, saturation mask,
/// variance, weighted add), distinct frames in turn.
pub fn demux_fps(width: u32, height: u32, frames: u32) -> Result<f64, String> {
    use crate::engine::accumulate::{NoiseModel, PoseAccumulator};
    use vilcap_api::{ClockTime, Frame, FrameMeta, PixelFormat};
    let distinct: Vec<Frame> = (0..16u32)
        .map(|j| Frame {
            meta: FrameMeta {
                camera: "bench".into(),
                sequence_number: u64::from(j),
                exposure_secs: 0.01 * f64::from(j + 1),
                gain_db: 0.0,
                pixel_format: PixelFormat::Mono16,
                bit_depth: 12,
                pedestal_counts: 64.0,
                exposure_start: ClockTime::ZERO,
                device_timestamp_secs: None,
                received: ClockTime::ZERO,
                width,
                height,
            },
            samples: (0..width * height).map(|i| (vilcap_twin::hash::splitmix64(u64::from(i) ^ (u64::from(j) << 40)) % 4000) as u16).collect(),
        })
        .collect();
    let noise = NoiseModel { electrons_per_count: 2.0, read_noise_electrons: 6.0, full_well_electrons: None };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut acc = PoseAccumulator::new(width, height, threads);
    let start = Instant::now();
    for j in 0..frames {
        let weight = if j % 2 == 0 { 1.0 } else { -0.5 };
        acc.add(&distinct[(j % 16) as usize], weight, noise)?;
    }
    let secs = start.elapsed().as_secs_f64();
    let result = acc.finish();
    if result.value.len() != (width * height) as usize {
        return Err("the accumulator lost pixels".into());
    }
    Ok(f64::from(frames) / secs)
}
