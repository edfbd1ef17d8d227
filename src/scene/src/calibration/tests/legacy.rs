use crate::calibration::*;
use crate::input_error::InputErrorKind as K;
use std::path::Path;

fn shipped() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../calibration/sim/calibration.toml")
}

#[test]
fn the_shipped_placeholder_still_loads_as_an_empty_set() {
    let set = CalibrationSet::load(&shipped()).unwrap();
    assert_eq!(set.format_version, LEGACY_FORMAT_VERSION);
    assert_eq!(set.rig, "sim");
    assert_eq!(set.kind.as_deref(), Some("plain-simulator"));
    assert!(set.require_screen().is_err());
    // Its hash as read is the file's, which the sim rig file names.
    let bytes = std::fs::read(shipped()).unwrap();
    assert_eq!(set.source.file_sha256, Some(crate::hash::ContentHash::of(&bytes)));
}

#[test]
fn format_1_with_tables_is_refused_with_the_migration() {
    let text = "format_version = 1\nrig = \"sim\"\n[region_scales]\nformat_version = 1\nscales_counts_per_sec = [1.0]\n";
    let e = CalibrationSet::parse(text, "c.toml").unwrap_err();
    assert_eq!(e.kind, K::Contradiction);
    assert!(e.reason.contains("format_version = 2"), "{e}");
}

#[test]
fn format_2_needs_provenance() {
    let e = CalibrationSet::parse("format_version = 2\nrig = \"sim\"\n", "c.toml").unwrap_err();
    assert_eq!(e.kind, K::MissingKey);
    assert_eq!(e.field.as_deref(), Some("provenance"));
}
