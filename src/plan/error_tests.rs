//! One test per input-fault category: the exact one-line message (snapshotted, temp
//! path filtered to `[TMP]`) and the kind the binary maps to an exit code.

use super::test_fixture::{base_with, Fixture, BASE};
use super::{check_disk, compile, CompileOptions, SequenceSource};
use vilcap_scene::{InputError, InputErrorKind as K};

fn check(fx: &Fixture, name: &str, err: &InputError, kind: K) {
    assert_eq!(err.kind, kind, "{err}");
    let message = err.to_string();
    assert!(!message.contains('\n'), "one line: {message}");
    fx.settings().bind(|| insta::assert_snapshot!(name, message));
}

fn case(name: &str, from: &str, to: &str, kind: K) {
    let fx = Fixture::new();
    let err = fx.error(&base_with(from, to));
    check(&fx, name, &err, kind);
}

#[test]
fn the_base_fixture_compiles() {
    // Every test below breaks one thing in it; a broken base would make them vacuous.
    let plan = Fixture::new().compile(BASE, true).expect("base compiles");
    assert_eq!(plan.totals.poses, 2 + 10 + 2);
}

#[test]
fn syntax() {
    case("syntax", "seed = 7", "seed = = 7", K::Syntax);
}

#[test]
fn unknown_key() {
    case("unknown_key", "exposure_secs = 0.02\nweight = -1.0", "exposure_secs = 0.02\ncolour = \"red\"\nweight = -1.0", K::UnknownKey);
}

#[test]
fn unknown_key_of_another_segment_kind() {
    case("unknown_key_segment", "kind = \"views\"\n", "kind = \"views\"\ncount = 3\n", K::UnknownKey);
}

#[test]
fn wrong_type() {
    case("wrong_type", "pan_step_deg = 45.0", "pan_step_deg = \"45\"", K::WrongType);
}

#[test]
fn missing_key() {
    case("missing_key", "seed = 7\n", "", K::MissingKey);
}

#[test]
fn missing_key_in_a_segment() {
    case("missing_key_segment", "pan_step_deg = 45.0\n", "", K::MissingKey);
}

#[test]
fn missing_key_in_a_pattern() {
    case("missing_key_pattern", "weight = -1.0\n", "", K::MissingKey);
}

#[test]
fn unit_less_key() {
    case("unit_less", "exposure_secs = 0.02\nweight = -1.0", "exposure = 0.02\nweight = -1.0", K::Unit);
}

#[test]
fn wrong_unit_key() {
    case("wrong_unit", "exposure_secs = 0.02\nweight = -1.0", "exposure_ms = 20\nweight = -1.0", K::Unit);
}

#[test]
fn limit_pose_pan() {
    case("limit_pan", "pan_stop_deg = 90.0", "pan_stop_deg = 180.0", K::Limit);
}

#[test]
fn limit_approach_point() {
    // -150° is the rig's limit itself; the approach from 1° below is not.
    case("limit_approach", "views_deg = [[10.0, 0.0], [-20.0, 5.0]]", "views_deg = [[10.0, 0.0], [-150.0, 5.0]]", K::Limit);
}

#[test]
fn limit_speed() {
    case("limit_speed", "speed_deg_per_sec = 45.0", "speed_deg_per_sec = 90.0", K::Limit);
}

#[test]
fn limit_exposure() {
    case("limit_exposure", "exposure_secs = 0.02\nweight = -1.0", "exposure_secs = 3.0\nweight = -1.0", K::Limit);
}

#[test]
fn limit_gain() {
    case("limit_gain", "exposure_secs = 0.02\nweight = 1.0", "exposure_secs = 0.02\ngain_db = 30.0\nweight = 1.0", K::Limit);
}

#[test]
fn contradiction_grid_start_after_stop() {
    case("contradiction_grid", "pan_start_deg = -90.0", "pan_start_deg = 100.0", K::Contradiction);
}

#[test]
fn contradiction_step_not_positive() {
    case("contradiction_step", "pan_step_deg = 45.0", "pan_step_deg = 0.0", K::Contradiction);
}

#[test]
fn contradiction_pattern_without_drive_or_image() {
    case("contradiction_pattern", "drive = [0.0, 0.0, 0.0]\n", "", K::Contradiction);
}

#[test]
fn contradiction_adaptive_count() {
    case("contradiction_count", "count = 2", "count = 4", K::Contradiction);
}

#[test]
fn contradiction_grab_timeout() {
    case("contradiction_timeout", "seed = 7\n", "seed = 7\ngrab_timeout_secs = 0.04\n", K::Contradiction);
}

#[test]
fn missing_rig_file() {
    case("missing_rig", "rig = \"sim\"", "rig = \"lab\"", K::MissingFile);
}

#[test]
fn missing_pattern_image() {
    case("missing_image", "drive = [1.0, 1.0, 1.0]\n", "image_file = \"stripes.png\"\n", K::MissingFile);
}

#[test]
fn hash_mismatch_rig() {
    case("hash_rig", "seed = 7\n", "seed = 7\nrig_sha256 = \"sha256:00\"\n", K::HashMismatch);
}

#[test]
fn hash_mismatch_calibration() {
    case("hash_calibration", "seed = 7\n", "seed = 7\ncalibration_sha256 = \"sha256:00\"\n", K::HashMismatch);
}

#[test]
fn empty_plan_no_segments() {
    let text = &BASE[..BASE.find("[[segments]]").expect("segments")];
    let fx = Fixture::new();
    check(&fx, "empty_segments", &fx.error(text), K::EmptyPlan);
}

#[test]
fn empty_plan_no_patterns() {
    let start = BASE.find("[[patterns]]").expect("patterns");
    let end = BASE.find("[[segments]]").expect("segments");
    let text = format!("{}{}", &BASE[..start], &BASE[end..]);
    let fx = Fixture::new();
    check(&fx, "empty_patterns", &fx.error(&text), K::EmptyPlan);
}

#[test]
fn duplicate_pattern_name() {
    case("duplicate_pattern", "name = \"black\"", "name = \"white\"", K::Duplicate);
}

#[test]
fn duplicate_camera() {
    case("duplicate_camera", "seed = 7\n", "seed = 7\ncameras = [\"cam0\", \"cam0\"]\n", K::Duplicate);
}

#[test]
fn disk_too_small() {
    let fx = Fixture::new();
    let plan = fx.compile(BASE, false).expect("base compiles");
    let runs_root = fx.path().join("runs");
    let err = check_disk(&plan, &runs_root, 1000).expect_err("1000 bytes cannot hold a run");
    check(&fx, "disk_too_small", &err, K::DiskTooSmall);
    assert!(err.reason.contains(&format!("needs {} bytes", plan.totals.disk_bytes)), "{err}");
    assert!(check_disk(&plan, &runs_root, plan.totals.disk_bytes).is_ok(), "exactly enough is enough");
}

#[test]
fn unknown_camera_is_an_invalid_value() {
    case("unknown_camera", "seed = 7\n", "seed = 7\ncameras = [\"cam9\"]\n", K::InvalidValue);
}

#[test]
fn drive_outside_unit_range_is_an_invalid_value() {
    case("drive_range", "drive = [1.0, 1.0, 1.0]", "drive = [1.0, 1.5, 1.0]", K::InvalidValue);
}

#[test]
fn wrong_format_version_is_an_invalid_value() {
    case("format_version", "format_version = 1", "format_version = 2", K::InvalidValue);
}

#[test]
fn unknown_segment_kind_is_an_invalid_value() {
    case("segment_kind", "kind = \"views\"", "kind = \"spiral\"", K::InvalidValue);
}

#[test]
fn embedded_sequence_with_an_image_has_no_folder() {
    // The embedded demo has no folder; an image it named could not be found at run time.
    let fx = Fixture::new();
    let seq = SequenceSource { text: base_with("drive = [1.0, 1.0, 1.0]\n", "image_file = \"a.png\"\n"), source: "embedded:x".into(), folder: None };
    let opts = CompileOptions { dry_run: true, calibration_root: fx.path().to_path_buf() };
    let rig = super::resolve_rig(&seq, &opts).expect("rig");
    let err = compile(&seq, &rig, &opts).expect_err("no folder");
    check(&fx, "embedded_image", &err, K::MissingFile);
}

#[test]
fn a_present_image_that_is_a_png_compiles_and_one_that_is_not_is_refused() {
    let fx = Fixture::new();
    let png = image::RgbImage::from_pixel(4, 2, image::Rgb([255, 0, 0]));
    png.save(fx.path().join("red.png")).expect("write png");
    fx.write("bad.png", "not a png");
    let ok = fx.compile(&base_with("drive = [1.0, 1.0, 1.0]\n", "image_file = \"red.png\"\n"), true).expect("compiles");
    assert_eq!(ok.patterns[0].image_file.as_deref(), Some("red.png"));
    assert_eq!(ok.patterns[0].drive_rgb, [1.0, 1.0, 1.0], "drive defaults to a unit scale");
    let err = fx.error(&base_with("drive = [1.0, 1.0, 1.0]\n", "image_file = \"bad.png\"\n"));
    assert_eq!(err.kind, K::InvalidValue, "{err}");
}
