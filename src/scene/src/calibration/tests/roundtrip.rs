use super::fixture::*;
use crate::calibration::*;

#[test]
fn every_type_round_trips_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let saved = full_set().save(dir.path(), "calibration").unwrap();
    let loaded = CalibrationSet::load(&saved.toml_path).unwrap();
    // Equality would pass NaN-free data with -0.0 == 0.0; compare the bits too.
    assert_eq!(format!("{loaded:?}"), format!("{:?}", saved.set));
    let c = &loaded.cameras[0].intrinsics.as_ref().unwrap().distortion_coefficients;
    assert_eq!(c[3].to_bits(), (-0.0f64).to_bits());
    assert_eq!(c[4].to_bits(), 5e-324f64.to_bits());
    assert_eq!(loaded.provenance.as_ref().unwrap().residuals["reprojection_rms_px"].to_bits(), (0.1f64 + 0.2).to_bits());
    let m = &loaded.screen.as_ref().unwrap().dense_map.as_ref().unwrap().image;
    let want = &saved.set.screen.as_ref().unwrap().dense_map.as_ref().unwrap().image;
    for ((_, a), (_, b)) in m.channels.iter().zip(&want.channels) {
        assert_eq!(a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    }
    // The maps came back (not just their names).
    assert_eq!(loaded.cameras[0].flat_field.as_ref().unwrap().gain_at(3, 2), Some(0.5 + 0.1 * 11.0 / 7.0));
}

#[test]
fn saving_twice_gives_the_same_bytes_and_hash() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let first = full_set().save(a.path(), "calibration").unwrap();
    let loaded = CalibrationSet::load(&first.toml_path).unwrap();
    let second = loaded.save(b.path(), "calibration").unwrap();
    assert_eq!(first.content_hash, second.content_hash);
    assert_eq!(std::fs::read(&first.toml_path).unwrap(), std::fs::read(&second.toml_path).unwrap());
    assert_eq!(full_set().content_hash().unwrap(), first.content_hash);
    // What the rig file names: the hash of the file's bytes.
    assert_eq!(crate::hash::ContentHash::of(&std::fs::read(&first.toml_path).unwrap()), first.content_hash);
    assert_eq!(loaded.source.file_sha256.as_ref(), Some(&first.content_hash));
}

#[test]
fn a_change_of_one_map_sample_changes_the_hash() {
    let mut set = full_set();
    let before = set.content_hash().unwrap();
    set.cameras[0].flat_field.as_mut().unwrap().map.image.channels[0].1[5] += 1e-3;
    assert_ne!(set.content_hash().unwrap(), before);
}

#[test]
fn sidecars_are_named_by_role_and_content() {
    let dir = tempfile::tempdir().unwrap();
    let saved = full_set().save(dir.path(), "calibration").unwrap();
    assert_eq!(saved.sidecar_paths.len(), 4);
    let flat = &saved.set.cameras[0].flat_field.as_ref().unwrap().map;
    assert!(flat.path.starts_with("cam0-flat_field-") && flat.path.ends_with(".exr"), "{}", flat.path);
    assert!(dir.path().join(&flat.path).exists());
}

#[test]
fn the_saved_file_reads_like_the_documented_example() {
    let text = full_set().to_toml().unwrap();
    for line in ["format_version = 2", "rig = \"sim\"", "[provenance]", "source = \"twin-truth\"", "[[cameras]]", "[cameras.photon_transfer]", "distortion_model = \"rational_polynomial\"", "[[screen.planes]]"] {
        assert!(text.contains(line), "missing `{line}` in\n{text}");
    }
}
