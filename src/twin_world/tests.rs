//! The rig file's world as the renderer's: what is refused, and the exactness of the
//! uniform-frame shortcut and of the box filter on a uniform pixel frame.

use super::*;
use std::sync::Arc;
use vilcap_api::{FrameContent, ProjectorFrame};
use vilcap_scene::LoadedRig;
use vilcap_twin::devices::{RenderRequest, SceneRenderer};
use vilcap_twin::rig::DriveFrame;

fn sim_rig() -> LoadedRig {
    LoadedRig::from_embedded(crate::embedded::SIM_RIG_NAME, crate::embedded::SIM_RIG, crate::embedded::SIM_CALIBRATION).unwrap()
}

#[test]
fn bounces_the_renderer_does_not_model_are_refused_with_the_field() {
    let rig = sim_rig();
    let mut world = rig.world.clone().unwrap();
    // Deeper paths are rendered as far as the twin models them (a flat screen has no
    // wall-to-wall light, so depth 3 renders what depth 1 does).
    world.spec.light_paths.path_depth = 3;
    assert!(rig_world(&rig.rig, &world, 4).is_ok());
    world.spec.light_paths.path_depth = 99;
    let e = rig_world(&rig.rig, &world, 4).unwrap_err().to_string();
    assert!(e.contains("world.light_paths.path_depth"), "{e}");
    world.spec.light_paths.path_depth = 1;
    world.spec.light_paths.object_interreflection = true;
    let e = rig_world(&rig.rig, &world, 4).unwrap_err().to_string();
    assert!(e.starts_with("rig sim: world.light_paths.object_interreflection:"), "{e}");
    world.spec.light_paths.object_interreflection = false;
    // The board's bounce is screen → board → object: depth 2.
    let e = rig_world(&rig.rig, &world, 4).unwrap_err().to_string();
    assert!(e.starts_with("rig sim: world.light_paths.path_depth:") && e.contains("board_bounce"), "{e}");
    world.spec.light_paths.path_depth = 2;
    assert!(rig_world(&rig.rig, &world, 3).unwrap_err().to_string().contains("does not divide by the decimation 3"));
}

#[test]
fn the_board_is_a_printed_lambertian_plate_of_the_tag_grid_and_its_margin_and_bounces_light() {
    let rig = sim_rig();
    let world = rig.world.as_ref().unwrap();
    let w = rig_world(&rig.rig, world, 4).unwrap();
    let board = w.board.as_ref().expect("the dry run renders the board");
    // Six by four 25 mm tags 6 mm apart and a 1 cm margin each side: 0.200 m by 0.138 m.
    assert!((2.0 * board.half_width_m - 0.200).abs() < 1e-12 && (2.0 * board.half_height_m - 0.138).abs() < 1e-12, "{board:?}");
    // The print: card at 0.85 in the margin, the tags' black cells at 0.05 (a tag's
    // black border's corner cell), its mean over the grid between the two.
    let (hw, hh) = (board.half_width_m, board.half_height_m);
    assert_eq!(board.albedo_at(-hw + 0.002, hh - 0.002), 0.85);
    let corner_cell = 0.025 / 8.0 / 2.0;
    assert_eq!(board.albedo_at(-hw + 0.01 + corner_cell, hh - 0.01 - corner_cell), 0.05, "tag 0's top-left border cell");
    let mean = board.mean_albedo(-hw + 0.01, -hh + 0.01, hw - 0.01, hh - 0.01);
    assert!(mean > 0.3 && mean < 0.7, "{mean}");
    assert!(w.light_paths.board_bounce && w.light_paths.path_depth == 2);
}

/// A frame the dry run renders shows the board's tags where they are: the AprilTag
/// detector finds them in an image of the sim rig's world (pan and tilt at zero, the
/// screen white) through a long lens at cam0's place (the demo's own camera, f = 420 px,
/// sees a tag as about 10 px, too few for the detector), each with its own id, its
/// centre within half a pixel of the pinhole projection of that tag's centre.
#[test]
fn a_rendered_frame_shows_the_boards_tags_where_the_tracker_finds_them() {
    use vilcap_twin::rig::{PreparedRig, RigRenderOptions};
    let rig = sim_rig();
    let world = rig.world.as_ref().unwrap();
    let spec = &world.spec.board;
    let mut w = rig_world(&rig.rig, world, 4).unwrap();
    let eye = rig.rig.cameras[0].position_m;
    w.cameras[0] = vilcap_twin::rig::RigWorld::default_camera("tele", 640, 480, 2.0 * (0.1f64 / 1.07).atan(), eye).unwrap();
    let prepared = PreparedRig::new(w).unwrap();
    let world_from_board = world.world_from_board(0.0, 0.0);
    let options = RigRenderOptions { transport_cache: false, ..RigRenderOptions::dry_run() };
    let cache = prepared.prepare_pose(0, &world_from_board, &options).unwrap();
    let image = cache.render_frame(&prepared.screen_radiance(&DriveFrame::Uniform([1.0; 3])).unwrap()).unwrap();
    let board = prepared.world().board.clone().unwrap();
    // Grey: the card's brightest share at about 230.
    let mut green: Vec<f64> = image.radiance_rel.iter().map(|p| p[1]).collect();
    green.sort_by(f64::total_cmp);
    let top = green[(green.len() as f64 * 0.995) as usize].max(1e-12);
    let pixels = image.radiance_rel.iter().map(|p| (230.0 * p[1] / top).clamp(0.0, 255.0) as u8).collect();
    let gray = vilcap_apriltag::GrayImage { width: image.width_px, height: image.height_px, pixels };
    let mut detector = vilcap_apriltag::Detector::new(&vilcap_apriltag::DetectorConfig { quad_decimate: 1.0, ..Default::default() }).unwrap();
    let found = detector.detect(&gray).unwrap();
    let camera = &prepared.world().cameras[0].pinhole;
    let pitch = spec.tag_size_m + spec.tag_gap_m;
    let (w_m, h_m) = (f64::from(spec.tag_cols) * pitch - spec.tag_gap_m, f64::from(spec.tag_rows) * pitch - spec.tag_gap_m);
    let mut worst = 0.0f64;
    for d in &found {
        let k = d.id - spec.first_tag_id;
        assert!(k < spec.tag_rows * spec.tag_cols, "tag {} is not on the board", d.id);
        let (r, c) = (f64::from(k / spec.tag_cols), f64::from(k % spec.tag_cols));
        let centre_plane = nalgebra::Point3::new(-w_m / 2.0 + c * pitch + spec.tag_size_m / 2.0, h_m / 2.0 - r * pitch - spec.tag_size_m / 2.0, 0.0);
        let centre = world_from_board * board.board_from_plane * centre_plane;
        let want = camera.project([centre.x, centre.y, centre.z]).unwrap();
        // The detector's pixel centres are at + ½, the renderer's at integers.
        worst = worst.max(((d.center_px[0] - 0.5 - want[0]).powi(2) + (d.center_px[1] - 0.5 - want[1]).powi(2)).sqrt());
    }
    assert!(found.len() >= 12, "{} of 24 tags found", found.len());
    assert!(worst < 0.5, "a tag's centre is {worst} px from its projection");
}

#[test]
fn the_room_is_rendered_from_its_reflectance_and_area_at_path_depth_two_or_more() {
    let rig = sim_rig();
    let mut world = rig.world.clone().unwrap();
    (world.spec.light_paths.board_bounce, world.spec.light_paths.path_depth) = (false, 1);
    world.spec.light_paths.room_bounce = true;
    let e = rig_world(&rig.rig, &world, 4).unwrap_err().to_string();
    assert!(e.starts_with("rig sim: world.light_paths.path_depth:") && e.contains("room_bounce"), "{e}");
    world.spec.light_paths.path_depth = 3;
    (world.spec.light_paths.room_reflectance_fraction, world.spec.light_paths.room_area_m2) = (0.1, 50.0);
    let w = rig_world(&rig.rig, &world, 4).unwrap();
    assert_eq!(w.light_paths.room, Some(vilcap_twin::rig::RoomBounce { reflectance_rel: 0.1, area_m2: 50.0 }));
    assert_eq!(w.light_paths.path_depth, 3);
}

fn frame(content: FrameContent) -> ProjectorFrame {
    ProjectorFrame { frame_code: 1, width: 1024, height: 768, content }
}

#[test]
fn uniform_frames_from_the_white_render_equal_direct_renders() {
    let rig = sim_rig();
    let world = rig.world.as_ref().unwrap();
    let pose = world.world_from_board(0.3, 0.1);
    // Without the frame code: the direct render below knows nothing of its cells.
    let renderer = TwinRenderer::new(
        rig_world(&rig.rig, world, 4).unwrap(),
        None,
        &TwinRenderOptions { render: vilcap_twin::rig::RigRenderOptions { threads: 2, ..TwinRenderOptions::dry_run().render }, ..TwinRenderOptions::dry_run() },
        &[0.5],
        (1024, 768),
        [0.0, 0.0, 0.05],
    )
    .unwrap();
    let render = |screen: Option<&ProjectorFrame>| renderer.render(&RenderRequest { camera_index: 0, world_from_board: &pose, screen, code_light: true }).unwrap();
    let grey = frame(FrameContent::Uniform([0.5, 0.25, 0.75]));
    let shortcut = render(Some(&grey));

    // The same frame rendered directly through a pose cache of its own.
    let prepared: &Arc<vilcap_twin::rig::PreparedRig> = renderer.prepared();
    let options = vilcap_twin::rig::RigRenderOptions { psf_sigma_px: Some(0.5), threads: 2, ..TwinRenderOptions::dry_run().render };
    let cache = prepared.prepare_pose_owned(0, &pose, &options).unwrap();
    let screen = prepared.screen_radiance(&DriveFrame::Uniform([0.5, 0.25, 0.75])).unwrap();
    let direct = cache.render_frame(&screen).unwrap();
    let s = 1.0 / renderer.white_reference_rel();
    let mut worst: f64 = 0.0;
    let peak = direct.radiance_rel.iter().flat_map(|v| v.iter()).fold(0.0f64, |a, b| a.max(*b)) * s;
    assert!(peak > 0.05, "the object is lit: {peak}");
    for (a, b) in shortcut.pixels().iter().zip(&direct.radiance_rel) {
        for c in 0..3 {
            worst = worst.max((a[c] - b[c] * s).abs());
        }
    }
    // A direct render sums each frame's light in f32 (transport.rs): the shortcut
    // agrees to that rounding (measured ≈ 2e-7 of the peak).
    assert!(worst <= 1e-6 * peak, "shortcut vs direct: {worst} (peak {peak})");

    // A pixel frame of the same drive goes through the box filter and the full render.
    let pixels: Arc<[f32]> = (0..1024 * 768).flat_map(|_| [0.5f32, 0.25, 0.75]).collect::<Vec<_>>().into();
    let filtered = render(Some(&frame(FrameContent::Pixels(pixels))));
    let worst = shortcut.pixels().iter().zip(filtered.pixels()).flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs())).fold(0.0, f64::max);
    assert!(worst <= 2e-6 * peak, "box-filtered uniform pixels vs uniform: {worst} (peak {peak})");
}

#[test]
fn a_corner_screens_wall_light_reaches_the_renderer_at_path_depth_two() {
    let rig = sim_rig();
    let mut world = rig.world.clone().unwrap();
    world.spec.screen.shape = "corner".into();
    world.spec.screen.corner_angle_deg = 90.0;
    world.spec.light_paths.corner_interreflection = true;
    world.spec.light_paths.path_depth = 1;
    let e = rig_world(&rig.rig, &world, 4).unwrap_err().to_string();
    assert!(e.contains("world.light_paths.path_depth") && e.contains("depth 2"), "{e}");
    world.spec.light_paths.path_depth = 2;
    let rw = rig_world(&rig.rig, &world, 4).unwrap();
    assert_eq!(rw.light_paths.wall_bounces(rw.screen.panels.len()), 1);
    // The walls' light adds to a uniform frame's screen radiance near the fold.
    let on = vilcap_twin::rig::PreparedRig::new(rw.clone()).unwrap();
    let mut off_world = rw;
    off_world.light_paths.corner_interreflection = false;
    let off = vilcap_twin::rig::PreparedRig::new(off_world).unwrap();
    let frame = vilcap_twin::rig::DriveFrame::Uniform([1.0; 3]);
    let (a, b) = (on.screen_radiance(&frame).unwrap(), off.screen_radiance(&frame).unwrap());
    let sum = |r: &vilcap_twin::rig::ScreenRadiance| r.radiance_rel.iter().map(|l| l[1]).sum::<f64>();
    let gain = sum(&a) / sum(&b);
    assert!(gain > 1.02 && gain < 1.5, "the walls add light: {gain}");
}
