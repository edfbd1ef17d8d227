//! Export, read scene.json back, and check every field and file.

use super::*;
use crate::hash::ContentHash;
use crate::probe::{read_probe_exr, EnvRotation, LatLongProbe};
use crate::rig::LoadedRig;
use exr::prelude::FlatSamples;
use nalgebra::Vector3;
use std::path::Path;

fn twin() -> LoadedRig {
    LoadedRig::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../calibration/twin/rig.toml")).unwrap()
}

fn probe() -> LatLongProbe {
    LatLongProbe::from_fn(16, 8, |d| [1.0 + d[2], 0.5 + 0.25 * d[0], 0.1 + d[1].abs()]).unwrap()
}

fn frame(frame: u32, w: usize, h: usize) -> ScreenFrame {
    let rgb = (0..w * h).map(|i| [i as f32 * 0.5, frame as f32, 0.25]).collect();
    ScreenFrame { frame, plane: 0, width_px: w, height_px: h, rgb }
}

/// The file's bytes hash as the JSON says.
fn check_file(dir: &Path, f: &FileRef) {
    let bytes = std::fs::read(dir.join(&f.path)).unwrap_or_else(|e| panic!("{}: {e}", f.path));
    assert_eq!(ContentHash::of(&bytes).0, f.sha256, "{}", f.path);
}

fn read_rgb(path: &Path) -> (usize, usize, Vec<[f32; 3]>) {
    let image = exr::prelude::read_first_flat_layer_from_file(path).unwrap();
    let layer = &image.layer_data;
    let plane = |name: &str| -> Vec<f32> {
        let ch = layer.channel_data.list.iter().find(|c| c.name.to_string() == name).unwrap();
        match &ch.sample_data {
            FlatSamples::F32(v) => v.clone(),
            other => panic!("{name}: {other:?}"),
        }
    };
    let (r, g, b) = (plane("R"), plane("G"), plane("B"));
    (layer.size.0, layer.size.1, (0..r.len()).map(|i| [r[i], g[i], b[i]]).collect())
}

#[test]
fn an_export_reads_back_field_for_field_and_its_files_hash_as_stated() {
    let rig = twin();
    let world = rig.world.as_ref().unwrap();
    let poses = [world.world_from_board(0.0, 0.0), world.world_from_board(0.5, -0.2)];
    let frames = [frame(0, 8, 6), frame(1, 8, 6)];
    let probe = probe();
    let env = EnvRotation::spin(0.3).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let input = SceneInput { world, rig: &rig.rig, probe: &probe, env, world_from_board: &poses, screen_frames: &frames };
    let written = export_scene(dir.path(), &input).unwrap();

    let back = read_scene_json(&dir.path().join("scene.json")).unwrap();
    assert_eq!(back, written, "scene.json round-trips through serde");
    assert_eq!(back.format_version, SCENE_FORMAT_VERSION);

    // Files exist and hash as stated.
    check_file(dir.path(), &back.object.mesh);
    check_file(dir.path(), &back.probe.file);
    assert_eq!(back.screen.radiance_frames.len(), 2);
    for f in &back.screen.radiance_frames {
        check_file(dir.path(), &f.file);
    }
    // …and hold what was given.
    let mesh = crate::mesh::load_mesh(&dir.path().join(&back.object.mesh.path)).unwrap().mesh;
    assert_eq!(mesh.triangles.len(), world.object_mesh.triangles.len());
    for t in 0..mesh.triangles.len() {
        assert_eq!(mesh.corners_m(t), world.object_mesh.corners_m(t), "triangle {t}");
    }
    assert_eq!(back.object.mesh_content_hash, world.object_mesh.content_hash().0);
    assert_eq!(read_probe_exr(&dir.path().join("probe.exr")).unwrap(), probe);
    let (w, h, rgb) = read_rgb(&dir.path().join(&back.screen.radiance_frames[1].file.path));
    assert_eq!((w, h), (8, 6));
    assert_eq!(rgb, frames[1].rgb);

    // The numbers a renderer needs.
    let spec = &world.spec;
    assert_eq!((back.probe.width_px, back.probe.height_px, back.probe.spin_rad), (16, 8, 0.3));
    assert_eq!(back.probe.camera_from_probe, world.spec.camera_from_probe_rel);
    assert_ne!(back.probe.camera_from_probe[0][1], 0.0, "the twin rig's C is not diagonal");
    let r = env.probe_from_board();
    assert_eq!(back.probe.r_env_probe_from_board[0][1], r.matrix()[(0, 1)]);
    assert!(back.probe.convention.contains("u = 0.5 along +x"));
    let object = back.materials.iter().find(|m| m.name == back.object.material).unwrap();
    assert_eq!((object.albedo, object.f0, object.alpha), (Some(spec.object.albedo_fraction), Some(spec.object.f0_fraction), Some(spec.object.ggx_alpha_rel)));
    assert_eq!(back.object.poses.len(), 2);
    let p1 = poses[1].to_homogeneous();
    assert_eq!(back.object.poses[1].world_from_board[1][3], p1[(1, 3)], "row-major, translation last");
    assert_eq!(back.screen.planes, spec.screen.planes());
    let cam = &back.cameras[0];
    assert_eq!((cam.name.as_str(), cam.intrinsics.fx_px, cam.width_px), ("cam0", 1100.0, 1024));
    assert_eq!(cam.distortion[0], spec.cameras["cam0"].k1_rel);
    // The camera's +z column is its forward direction, its position the translation.
    let f = Vector3::from(rig.rig.cameras[0].forward).normalize();
    let m = cam.world_from_camera;
    assert!((Vector3::new(m[0][2], m[1][2], m[2][2]) - f).norm() < 1e-12);
    assert_eq!([m[0][3], m[1][3], m[2][3]], rig.rig.cameras[0].position_m);
    assert_eq!(back.light_paths, spec.light_paths);
    assert_eq!(back.projector.intrinsics.fx_px, 1.6 * 1024.0);
    assert!(back.mirror_sphere.is_none());
    assert!(!dir.path().join("scene.json.partial").exists());
}

#[test]
fn a_sphere_is_exported_with_its_chrome() {
    let text = format!(
        "{}\n[world.sphere]\ncentre_board_m = [0.1, 0.0, 0.03]\nradius_m = 0.02\nn_rel = [2.9, 2.9, 2.9]\nk_rel = [3.1, 3.1, 3.1]\n",
        include_str!("../../../../calibration/twin/rig.toml")
    );
    let rig = crate::rig::RigFile::parse(&text, "t.toml").unwrap();
    let world = crate::world::World::resolve(rig.world.as_ref().unwrap(), &rig, None, &text, "t.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let poses = [world.world_from_board(0.0, 0.0)];
    let probe = probe();
    let input = SceneInput { world: &world, rig: &rig, probe: &probe, env: EnvRotation::default(), world_from_board: &poses, screen_frames: &[] };
    let scene = export_scene(dir.path(), &input).unwrap();
    let s = scene.mirror_sphere.as_ref().unwrap();
    assert_eq!((s.centre_board_m, s.radius_m), ([0.1, 0.0, 0.03], 0.02));
    let m = scene.materials.iter().find(|m| m.name == s.material).unwrap();
    assert_eq!((m.model.as_str(), m.ior_n, m.ior_k), ("chrome-conductor", Some([2.9; 3]), Some([3.1; 3])));
    assert_eq!(read_scene_json(&dir.path().join("scene.json")).unwrap(), scene);
}

#[test]
fn an_export_without_poses_or_with_a_frame_for_a_missing_plane_is_refused() {
    let rig = twin();
    let world = rig.world.as_ref().unwrap();
    let probe = probe();
    let dir = tempfile::tempdir().unwrap();
    let mut input = SceneInput { world, rig: &rig.rig, probe: &probe, env: EnvRotation::default(), world_from_board: &[], screen_frames: &[] };
    let e = export_scene(dir.path(), &input).unwrap_err();
    assert_eq!(e.to_string(), "scene export: no poses: give at least one world_from_board");
    let poses = [world.world_from_board(0.0, 0.0)];
    let mut bad = frame(3, 4, 3);
    bad.plane = 1;
    let frames = [bad];
    input.world_from_board = &poses;
    input.screen_frames = &frames;
    let e = export_scene(dir.path(), &input).unwrap_err();
    assert_eq!(e.to_string(), "scene export: frame 3 names plane 1; the screen has 1");
    assert!(!dir.path().join("scene.json").exists(), "nothing half-written");
    let mut short = frame(0, 4, 3);
    short.rgb.pop();
    input.screen_frames = std::slice::from_ref(&short);
    assert!(matches!(export_scene(dir.path(), &input), Err(ExportError::Io { .. })));
}
