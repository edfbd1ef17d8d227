use super::fixture::*;
use crate::calibration::*;
use crate::input_error::InputErrorKind as K;

fn saved() -> (tempfile::TempDir, SavedCalibration) {
    let dir = tempfile::tempdir().unwrap();
    let saved = full_set().save(dir.path(), "calibration").unwrap();
    (dir, saved)
}

#[test]
fn a_sidecar_whose_hash_does_not_match_is_refused() {
    let (dir, saved) = saved();
    let rel = &saved.set.screen_flat_field.as_ref().unwrap().map.path;
    let path = dir.path().join(rel);
    let mut bytes = std::fs::read(&path).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(&path, bytes).unwrap();
    let e = CalibrationSet::load(&saved.toml_path).unwrap_err();
    assert_eq!(e.input_kind(), Some(K::HashMismatch), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("screen_flat_field.map.sha256") && msg.contains(rel.as_str()), "{msg}");
}

#[test]
fn a_missing_sidecar_is_refused() {
    let (dir, saved) = saved();
    let rel = &saved.set.cameras[0].black_level.as_ref().unwrap().map.as_ref().unwrap().path;
    std::fs::remove_file(dir.path().join(rel)).unwrap();
    let e = CalibrationSet::load(&saved.toml_path).unwrap_err();
    assert_eq!(e.input_kind(), Some(K::MissingFile), "{e}");
    assert!(e.to_string().contains("cameras[0].black_level.map.path"), "{e}");
}

#[test]
fn a_sidecar_path_that_leaves_the_folder_is_refused() {
    let (_dir, saved) = saved();
    let text = std::fs::read_to_string(&saved.toml_path).unwrap();
    let rel = saved.set.screen_flat_field.as_ref().unwrap().map.path.clone();
    std::fs::write(&saved.toml_path, text.replace(&rel, &format!("../{rel}"))).unwrap();
    let e = CalibrationSet::load(&saved.toml_path).unwrap_err();
    assert_eq!(e.input_kind(), Some(K::InvalidValue), "{e}");
    assert!(e.to_string().contains("relative path inside"), "{e}");
}

#[test]
fn a_sidecar_of_another_size_than_stated_is_refused() {
    let (dir, saved) = saved();
    // Put a 2 × 2 map, correctly hashed, where a 4 × 3 one is stated.
    let small = FlatField::new(2, 2, vec![1.0; 4]).map.encode().unwrap();
    let rel = saved.set.cameras[0].flat_field.as_ref().unwrap().map.path.clone();
    std::fs::write(dir.path().join(&rel), &small).unwrap();
    let text = std::fs::read_to_string(&saved.toml_path).unwrap();
    let old = &saved.set.cameras[0].flat_field.as_ref().unwrap().map.sha256;
    std::fs::write(&saved.toml_path, text.replace(old.as_str(), &crate::hash::ContentHash::of(&small).0)).unwrap();
    let e = CalibrationSet::load(&saved.toml_path).unwrap_err();
    assert!(e.to_string().contains("2 × 2") && e.to_string().contains("4 × 3"), "{e}");
}

#[test]
fn the_dense_screen_map_is_used_and_never_crosses_the_fold() {
    let s = screen();
    // Inside plane 0, between samples: bilinear.
    let p = s.screen_point_m(nalgebra::Point2::new(1.5, 2.5)).unwrap();
    assert!((p.x - 0.015).abs() < 1e-7 && (p.y - 0.025).abs() < 1e-7, "{p}");
    // Just left of the fold (x = 3.5): the right neighbour is on the other plane, so the
    // nearest same-plane sample answers instead of a blend across the fold.
    let p = s.screen_point_m(nalgebra::Point2::new(3.4, 1.0)).unwrap();
    assert!((p.x - 0.03).abs() < 1e-7, "{p}");
    assert_eq!(s.plane_of(nalgebra::Point2::new(3.6, 0.0)), 1);
}
