//! The compose shader against its CPU reference (vilcap-illumination's compose module).

use crate::support::serial;
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use vilcap_illumination::compose::{
    centred_screen, compose_frame, max_error_steps, ComposeSetup, FramePose, MipLevel, ProbeMips, RegionGrid, ScreenPixels,
};
use vilcap_illumination::levels::{gamma_with_knee_response, LevelRange};
use vilcap_projector::compose::GpuComposer;
use vilcap_projector::{AdapterChoice, HeadlessConfig};
use vilcap_scene::calibration::{Mixing, MIXING_FORMAT_VERSION};

const W: u32 = 203;
const H: u32 = 151;

/// A probe with a smooth sky over several decades and a bright small sun, and a 2×2
/// box-filtered mip chain (any chain will do: both sides read the same texels).
fn mips() -> ProbeMips {
    let (w, h) = (128u32, 64u32);
    let mut levels = vec![MipLevel {
        width: w,
        height: h,
        rgba: (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
                let sun = if (x - 0.3).abs() < 0.02 && (y - 0.45).abs() < 0.03 { 400.0 } else { 0.0 };
                [0.02 + 3.0 * x * y + sun, 0.5 * (1.0 - y) + sun, 0.1 + 10.0 * x * x, 1.0]
            })
            .collect(),
    }];
    while levels.last().is_some_and(|l| l.width > 1 && l.height > 1) {
        let l = levels.last().unwrap();
        let (nw, nh) = (l.width / 2, l.height / 2);
        let mut rgba = vec![[0f32; 4]; (nw * nh) as usize];
        for y in 0..nh {
            for x in 0..nw {
                for c in 0..4 {
                    let at = |dx: u32, dy: u32| l.rgba[((2 * y + dy) * l.width + 2 * x + dx) as usize][c];
                    rgba[(y * nw + x) as usize][c] = 0.25 * (at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1));
                }
            }
        }
        levels.push(MipLevel { width: nw, height: nh, rgba });
    }
    ProbeMips { levels }
}

#[test]
fn the_shader_shows_what_the_cpu_reference_shows_within_one_drive_step() {
    let _g = serial();
    let screen = ScreenPixels::from_calibration(&centred_screen(W, H, 1.22, 0.91, 0.8), None, RegionGrid { columns: 3, rows: 2 }).unwrap();
    let mixing = Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: [[900.0, 120.0, 30.0], [200.0, 1100.0, 90.0], [20.0, 150.0, 800.0]] };
    let range = LevelRange::new(-2, 3).unwrap();
    let setup = ComposeSetup::new(&mixing, &gamma_with_knee_response(2.2, 0.06), None, &[300.0, 250.0, 280.0, 310.0, 260.0, 290.0], range).unwrap();
    let mips = mips();
    // A pose with a turn and an offset of the object's point.
    let world_from_board = Isometry3::from_parts(Translation3::new(0.03, -0.02, 0.05), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4));
    let pose = FramePose::new(&world_from_board, Point3::new(0.01, 0.0, 0.02), &Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3));
    let mask: Vec<u8> = (0..W * H).map(|i| u8::from(i % 7 != 3)).collect();
    let config = HeadlessConfig::new("compose-test", W, H).with_adapter(AdapterChoice::Software);
    let mut gpu = GpuComposer::open(&config, &screen, &setup).expect("a software GPU adapter (CI installs Mesa's lavapipe)");
    gpu.set_probe(&mips).unwrap();
    gpu.set_mask(Some(&mask)).unwrap();
    let mut gpu_frames = Vec::new();
    let mut cpu_frames = Vec::new();
    for level in range.min..=range.max {
        let levels: Vec<Option<i32>> = (0..6).map(|r| if r == 4 { None } else { Some(level) }).collect();
        gpu_frames.push(gpu.compose_rgb(&pose, &levels).unwrap());
        cpu_frames.push(compose_frame(&screen, &setup, &pose, &mips, Some(&mask), &levels).unwrap().rgb);
    }
    let lit = cpu_frames.iter().flatten().filter(|v| **v > 0).count();
    assert!(lit > 10_000, "the composite is mostly dark: {lit}");
    let steps = max_error_steps(&setup, &gpu_frames, &cpu_frames);
    assert!(steps <= 1.0, "GPU and CPU differ by {steps} drive steps");
    let identical = gpu_frames.iter().zip(&cpu_frames).map(|(a, b)| a.iter().zip(b).filter(|(x, y)| x == y).count()).sum::<usize>();
    // Most drives agree bit for bit; the rest are the lowest levels of bright pixels,
    // which hold f32 rounding that a GPU's atan2 and sqrt do differently.
    assert!(identical as f64 > 0.95 * (6 * 3 * W * H) as f64, "only {identical} drive values agree exactly");
}

/// The frames of a pose share the pose pass; each frame picks its levels, by the frame
/// pass (regions at different levels) or by a copy (every region at one level, or
/// dark). A new pose, probe or mask runs the pose pass again. Checked, with poses
/// revisited: each level's frame against the CPU reference (the light over all levels
/// within a drive step), and a frame with regions at different levels and one dark,
/// pixel by pixel, against those frames.
#[test]
fn frames_of_a_pose_share_its_pass_and_a_new_pose_mask_or_probe_renews_it() {
    let _g = serial();
    let screen = ScreenPixels::from_calibration(&centred_screen(W, H, 1.22, 0.91, 0.8), None, RegionGrid { columns: 2, rows: 2 }).unwrap();
    let mixing = Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: [[900.0, 120.0, 30.0], [200.0, 1100.0, 90.0], [20.0, 150.0, 800.0]] };
    let range = LevelRange::new(-1, 2).unwrap();
    let setup = ComposeSetup::new(&mixing, &gamma_with_knee_response(2.2, 0.06), None, &[300.0, 250.0, 280.0, 310.0], range).unwrap();
    let pose = |turn: f64| {
        let world_from_board = Isometry3::from_parts(Translation3::new(0.02, 0.0, 0.03), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn));
        FramePose::new(&world_from_board, Point3::new(0.0, 0.01, 0.0), &Rotation3::identity())
    };
    let (a, b) = (pose(0.2), pose(1.1));
    let config = HeadlessConfig::new("compose-test", W, H).with_adapter(AdapterChoice::Software);
    let mut gpu = GpuComposer::open(&config, &screen, &setup).unwrap();
    let mixed = [Some(2), Some(-1), None, Some(0)];
    let check = |gpu: &mut GpuComposer, mips: &ProbeMips, pose: &FramePose, mask: Option<&[u8]>, what: &str| {
        let levels: Vec<i32> = (range.min..=range.max).collect();
        let got: Vec<Vec<u8>> = levels.iter().map(|l| gpu.compose_rgb(pose, &[Some(*l); 4]).unwrap()).collect();
        let want: Vec<Vec<u8>> = levels.iter().map(|l| compose_frame(&screen, &setup, pose, mips, mask, &[Some(*l); 4]).unwrap().rgb).collect();
        let steps = max_error_steps(&setup, &got, &want);
        assert!(steps <= 1.0, "{what}: {steps} drive steps from the CPU reference");
        let frame = gpu.compose_rgb(pose, &mixed).unwrap();
        for (i, px) in frame.chunks_exact(3).enumerate() {
            let shown = mixed[screen.region[i] as usize].map_or([0; 3], |l| {
                let at = &got[range.index_of(l).unwrap()][3 * i..3 * i + 3];
                [at[0], at[1], at[2]]
            });
            assert_eq!(px, shown, "{what}: pixel {i} of the mixed frame");
        }
        assert!(gpu.compose_rgb(pose, &[None; 4]).unwrap().iter().all(|v| *v == 0), "{what}: a dark frame");
        want.iter().flatten().filter(|v| **v > 0).count()
    };
    let mips = mips();
    gpu.set_probe(&mips).unwrap();
    let lit = check(&mut gpu, &mips, &a, None, "pose a");
    assert!(lit > 10_000, "pose a lights {lit} drive values");
    check(&mut gpu, &mips, &b, None, "pose b");
    check(&mut gpu, &mips, &a, None, "pose a again");
    let mask: Vec<u8> = (0..W * H).map(|i| u8::from((i / W) % 5 != 2)).collect();
    gpu.set_mask(Some(&mask)).unwrap();
    check(&mut gpu, &mips, &a, Some(&mask), "pose a, masked");
    gpu.set_mask(None).unwrap();
    check(&mut gpu, &mips, &a, None, "pose a, mask removed");
    // A probe ten times as bright: the pose's drives are made again.
    let mut brighter = mips.clone();
    brighter.levels.iter_mut().flat_map(|l| l.rgba.iter_mut()).for_each(|t| t.iter_mut().take(3).for_each(|c| *c *= 10.0));
    gpu.set_probe(&brighter).unwrap();
    check(&mut gpu, &brighter, &a, None, "pose a, brighter probe");
    assert!(gpu.compose(&a, &[Some(3), None, None, None]).unwrap_err().to_string().contains("outside the levels"));
}
