//! The twin's example rig passes; each refusal names file, field and reason exactly.

use super::*;
use crate::input_error::{InputError, InputErrorKind as K};
use crate::rig::{LoadedRig, RigFile};
use std::path::{Path, PathBuf};

const TWIN: &str = include_str!("../../../../calibration/twin/rig.toml");
const FILE: &str = "twin/rig.toml";

fn twin_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../calibration/twin")
}

/// The twin rig with one piece of text replaced (which must be there).
fn edit(from: &str, to: &str) -> String {
    assert!(TWIN.contains(from), "the twin rig has no `{from}`");
    TWIN.replacen(from, to, 1)
}

fn parse(text: &str) -> Result<RigFile, InputError> {
    RigFile::parse(text, FILE)
}

fn resolve(text: &str, folder: Option<&Path>) -> Result<World, InputError> {
    let rig = parse(text)?;
    World::resolve(rig.world.as_ref().expect("a [world]"), &rig, folder, text, FILE)
}

fn message(r: Result<World, InputError>) -> String {
    r.expect_err("refused").to_string()
}

#[test]
fn the_twin_and_sim_rigs_load_with_their_worlds() {
    let loaded = LoadedRig::load(&twin_dir().join("rig.toml")).unwrap();
    let world = loaded.world.as_ref().expect("resolved world");
    assert_eq!(world.object_source, "builtin:default-object");
    let spec = &world.spec;
    assert_eq!((spec.screen.width_m, spec.screen.height_m), (1.22, 0.91));
    assert_eq!(spec.cameras["cam0"].focal_px, 1100.0);
    assert_eq!(loaded.rig.projector.width_px, 1024);
    // The object sits on the board, 1 m from the screen.
    let c = world.object_bounds.centre_m;
    assert!((spec.screen.centre_m[1] - c[1] - 1.0).abs() < 0.01, "{c:?}");
    assert!(world.object_bounds.radius_m > 0.04 && world.object_bounds.radius_m < 0.05);
    // Radians inside.
    assert!((spec.pan_tilt.axis_non_orthogonality_rad() - 0.1f64.to_radians()).abs() < 1e-15);
    // The scan copy is a different, coarser mesh.
    let scan = world.scan_mesh().unwrap();
    assert!(scan.triangles.len() < world.object_mesh.triangles.len());

    // The sim rig's world is what the demo's dry run renders on the twin.
    let sim = LoadedRig::load(&twin_dir().join("../sim/rig.toml")).unwrap();
    assert!(sim.rig.world.is_some() && sim.world.is_some());
}

#[test]
fn the_world_is_strict_about_keys_and_units() {
    let e = parse(&edit("brdf = \"lambertian\"", "brdf = \"lambertian\"\ncolour = 1")).unwrap_err();
    assert_eq!(e.kind, K::UnknownKey);
    assert!(e.to_string().starts_with("twin/rig.toml:73:1: colour: unknown key `colour`; expected one of shape,"), "{e}");
    let e = parse(&edit("reflectance_fraction = [0.85, 0.85, 0.85]", "reflectance = [0.85, 0.85, 0.85]")).unwrap_err();
    assert_eq!(e.to_string(), "twin/rig.toml:69:1: reflectance: `reflectance` has no unit; write `reflectance_fraction` [unit]");
}

#[test]
fn refuses_the_object_inside_the_projector_beam() {
    let text = edit("position_m = [0.0, -0.3, 0.96]\nforward = [0.0, 1.3, -0.9]", "position_m = [0.0, -0.5, 0.06]\nforward = [0.0, 1.0, 0.0]");
    assert_eq!(
        message(resolve(&text, None)),
        "twin/rig.toml:129:1: world.object.position_m: at pan -151.0°, tilt -46.0° the object's bounding sphere (centre [0.035, -0.063, 0.020] m in the rig frame, radius 0.050 m) is inside the projector's beam to the screen: it would shadow the screen [contradiction]"
    );
}

#[test]
fn refuses_a_camera_inside_the_object() {
    let text = edit("position_m = [0.0, 0.85, -0.42]", "position_m = [0.0, 0.01, 0.05]");
    assert_eq!(
        message(resolve(&text, None)),
        "twin/rig.toml:45:1: cameras[0].position_m: camera `cam0` at [0.000, 0.010, 0.050] m is inside the object's bounding sphere (centre [0.018, -0.033, 0.043] m, radius 0.050 m) at pan -151.0°, tilt -22.2° [contradiction]"
    );
}

#[test]
fn refuses_a_negative_black_level_and_a_negative_reflectance() {
    let e = parse(&edit("black_level_fraction = 0.001", "black_level_fraction = -0.01")).unwrap_err();
    assert_eq!(e.to_string(), "twin/rig.toml:85:1: world.projector.black_level_fraction: -0.01 is negative; a physical quantity cannot be [invalid-value]");
    let e = parse(&edit("reflectance_fraction = [0.85, 0.85, 0.85]", "reflectance_fraction = [0.85, -0.1, 0.85]")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "twin/rig.toml:69:1: world.screen.reflectance_fraction: component 1: -0.1 is negative; a physical quantity cannot be [invalid-value]"
    );
    let e = parse(&edit("spreading_width_m = 0.002", "spreading_width_m = -0.002")).unwrap_err();
    assert_eq!(e.to_string(), "twin/rig.toml:73:1: world.screen.spreading_width_m: -0.002 is negative; a physical quantity cannot be [invalid-value]");
}

#[test]
fn refuses_a_reflectance_above_one() {
    let e = parse(&edit("reflectance_fraction = [0.85, 0.85, 0.85]", "reflectance_fraction = [0.85, 0.85, 1.2]")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "twin/rig.toml:69:1: world.screen.reflectance_fraction: component 2: 1.2 is above 1: a passive surface reflects at most the light it receives [invalid-value]"
    );
}

#[test]
fn refuses_a_missing_mesh_file_relative_to_the_rig_folder() {
    let dir = tempfile::tempdir().unwrap();
    let text = edit("builtin = \"default-object\"", "mesh_file = \"meshes/bunny.obj\"");
    let e = resolve(&text, Some(dir.path())).unwrap_err();
    assert_eq!(e.kind, K::MissingFile);
    assert_eq!(e.to_string().replace(&dir.path().display().to_string(), "DIR"), "twin/rig.toml:128:1: world.object.mesh_file: mesh file DIR/meshes/bunny.obj does not exist [missing-file]");
    // Found relative to the folder once it is there.
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    let m = crate::mesh::builtin::uv_sphere(0.04, 16, 8);
    crate::mesh::save_mesh(&dir.path().join("meshes/bunny.obj"), &m, crate::mesh::MeshFormat::Obj, "").unwrap();
    let world = resolve(&text, Some(dir.path())).unwrap();
    assert!(world.object_source.ends_with("meshes/bunny.obj"));
    assert_eq!(world.object_mesh.triangles.len(), m.triangles.len());
}

#[test]
fn refuses_a_mesh_that_fails_validation() {
    let dir = tempfile::tempdir().unwrap();
    // A cube without UVs: surface maps need them.
    let cube = crate::mesh::test_fixtures::cube_obj();
    std::fs::write(dir.path().join("cube.obj"), cube).unwrap();
    let text = edit("builtin = \"default-object\"", "mesh_file = \"cube.obj\"");
    let e = resolve(&text, Some(dir.path())).unwrap_err();
    assert_eq!(e.kind, K::MissingKey, "the mesh fault's own category");
    assert_eq!(
        e.to_string().replace(&dir.path().display().to_string(), "DIR"),
        "twin/rig.toml:128:1: world.object.mesh_file: mesh refused: DIR/cube.obj: the mesh has no texture coordinates, but surface maps are parameterised by UV; give a mesh with UVs (OBJ `vt`, PLY `u v`/`s t`) [missing-key]"
    );
}

#[test]
fn refuses_a_negative_or_singular_colour_transform_and_defaults_to_the_identity() {
    let c = "camera_from_probe_rel = [[0.82, 0.15, 0.03], [0.07, 0.86, 0.07], [0.02, 0.16, 0.82]]";
    let e = parse(&edit(c, "camera_from_probe_rel = [[0.82, 0.15, 0.03], [0.07, -0.1, 0.07], [0.02, 0.16, 0.82]]")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "twin/rig.toml:59:1: world.camera_from_probe_rel: row 1, column 1: -0.1 is negative; a probe colour would look negative to the camera [invalid-value]"
    );
    let e = parse(&edit(c, "camera_from_probe_rel = [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]")).unwrap_err();
    assert!(e.to_string().contains("world.camera_from_probe_rel: the colour transform is singular"), "{e}");
    let without = parse(&edit(c, "")).unwrap();
    assert_eq!(without.world.unwrap().camera_from_probe_rel, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
}

#[test]
fn refuses_a_board_whose_ink_is_not_darker_than_its_paper() {
    let text = edit("tag_family = \"tag36h11\"", "tag_family = \"tag36h11\"\npaper_fraction = 0.3\nink_fraction = 0.4");
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("world.board.ink_fraction: 0.4 is not darker than the paper's 0.3"), "{e}");
    let e = parse(&edit("tag_family = \"tag36h11\"", "tag_family = \"tag36h11\"\nalbedo_fraction = 0.6")).unwrap_err();
    assert!(e.to_string().contains("albedo_fraction"), "an old key is named: {e}");
}

#[test]
fn refuses_a_singular_mixing_matrix_and_accepts_a_diagonal_one() {
    let m = "mixing_rel = [[0.90, 0.10, 0.02], [0.08, 0.85, 0.07], [0.02, 0.12, 0.88]]";
    let e = parse(&edit(m, "mixing_rel = [[1.0, 2.0, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 1.0]]")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "twin/rig.toml:84:1: world.projector.mixing_rel: the mixing matrix is singular or nearly so (condition number inf > 1e6); the projector's drives need its inverse [invalid-value]"
    );
    let e = parse(&edit(m, "mixing_rel = [[1.0, -0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "twin/rig.toml:84:1: world.projector.mixing_rel: row 0, column 1: -0.1 is negative; a primary adds light to a channel, never removes it [invalid-value]"
    );
    let rig = parse(&edit(m, "mixing_rel = [[1.0, 0.0, 0.0], [0.0, 0.9, 0.0], [0.0, 0.0, 0.8]]")).unwrap();
    assert_eq!(rig.world.unwrap().projector.mixing_rel[1][1], 0.9);
}

const SPHERE: &str = "\n[world.sphere]\ncentre_board_m = [0.09, 0.0, 0.03]\nradius_m = 0.025\nmaterial = \"chrome\"\nf0_fraction = [0.55, 0.55, 0.55]\n";

#[test]
fn refuses_a_sphere_overlapping_the_object_and_accepts_one_beside_it() {
    let text = format!("{TWIN}{}", SPHERE.replace("0.09", "0.05"));
    assert_eq!(
        message(resolve(&text, None)),
        "twin/rig.toml:172:1: world.sphere.centre_board_m: the mirrored sphere (radius 0.025 m) overlaps the object's bounding sphere (centre [0.000, 0.000, 0.050] m, radius 0.043 m, board frame): centres 0.054 m apart, less than 0.068 m [contradiction]"
    );
    let world = resolve(&format!("{TWIN}{SPHERE}"), None).unwrap();
    assert_eq!(world.spec.sphere.unwrap().reflectance(), Some(SphereMaterial::ChromeSchlick { f0: [0.55; 3] }));
}

#[test]
fn refuses_either_or_fields_given_twice_or_not_at_all() {
    let e = parse(&edit("throw_ratio_rel = 1.6", "throw_ratio_rel = 1.6\nfx_px = 1600.0")).unwrap_err();
    assert_eq!(e.to_string(), "twin/rig.toml:81:1: world.projector.throw_ratio_rel: give fx_px and fy_px or throw_ratio_rel, not both [contradiction]");
    let e = parse(&edit("builtin = \"default-object\"", "builtin = \"teapot\"")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "twin/rig.toml:128:1: world.object.builtin: `teapot` is not a built-in object; expected one of default-object, sphere, torus [invalid-value]"
    );
    let text = format!("{TWIN}{}", SPHERE.replace("f0_fraction = [0.55, 0.55, 0.55]", "n_rel = [2.9, 2.9, 2.9]"));
    // k_rel is absent: the error points at its table.
    assert_eq!(parse(&text).unwrap_err().to_string(), "twin/rig.toml:171:1: world.sphere.k_rel: give both n_rel and k_rel [missing-key]");
}

#[test]
fn refuses_optics_for_an_unknown_camera_and_a_camera_without_optics() {
    let e = parse(&edit("[world.cameras.cam0]", "[world.cameras.cam1]")).unwrap_err();
    assert_eq!(e.to_string(), "twin/rig.toml:90:1: world.cameras.cam1: camera `cam1` is not in [[cameras]] (it has cam0) [invalid-value]");
    let second = TWIN.split("[simulation]").next().unwrap().split("[[cameras]]").nth(1).unwrap().replace("cam0", "cam1");
    let e = parse(&edit("[simulation]", &format!("[[cameras]]{second}[simulation]"))).unwrap_err();
    assert_eq!(e.to_string(), "twin/rig.toml:49:1: cameras[1].name: camera `cam1` has no [world.cameras.cam1] optics [missing-key]");
}

#[test]
fn refuses_a_room_that_is_a_mirror_box_or_smaller_than_a_rig() {
    let e = parse(&edit("room_bounce = false", "room_bounce = false\nroom_reflectance_fraction = 0.99")).unwrap_err().to_string();
    assert!(e.starts_with("twin/rig.toml:") && e.contains("world.light_paths.room_reflectance_fraction: 0.99 is not in [0, 0.95]"), "{e}");
    let e = parse(&edit("room_bounce = false", "room_bounce = false\nroom_area_m2 = 2.0")).unwrap_err().to_string();
    assert!(e.contains("world.light_paths.room_area_m2: 2 m² is smaller than a room around a rig"), "{e}");
    assert!(parse(&edit("room_bounce = false", "room_bounce = true\nroom_reflectance_fraction = 0.2\nroom_area_m2 = 40.0")).is_ok());
}
