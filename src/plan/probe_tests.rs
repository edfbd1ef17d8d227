//! The `[probe]` table and probe patterns: what compiles, and each refusal.

use super::test_fixture::{base_with, Fixture};
use vilcap_scene::InputErrorKind as K;

const PROBE: &str = "[probe]\nsource = \"sky\"\nlevels = [-1, 1]\n\n[[patterns]]\nname = \"white\"\nprobe_level = 0\nexposure_secs = 0.02\nweight = 1.0\n";
const WHITE: &str = "[[patterns]]\nname = \"white\"\ndrive = [1.0, 1.0, 1.0]\nexposure_secs = 0.02\nweight = 1.0\n";

#[test]
fn a_probe_pattern_compiles_with_its_probe() {
    let plan = Fixture::new().compile(&base_with(WHITE, PROBE), true).expect("compiles");
    let probe = plan.probe.expect("the plan keeps its probe");
    assert_eq!((probe.source.as_str(), probe.level_min, probe.level_max), ("sky", -1, 1));
    assert_eq!(plan.patterns[0].probe_level, Some(0));
}

#[test]
fn a_probe_pattern_without_a_probe_is_a_contradiction() {
    let text = base_with(WHITE, "[[patterns]]\nname = \"white\"\nprobe_level = 0\nexposure_secs = 0.02\nweight = 1.0\n");
    let err = Fixture::new().error(&text);
    assert_eq!(err.kind, K::Contradiction, "{err}");
    assert!(err.to_string().contains("no [probe]"), "{err}");
}

#[test]
fn a_level_outside_the_probe_levels_is_refused() {
    let err = Fixture::new().error(&base_with(WHITE, &PROBE.replace("probe_level = 0", "probe_level = 2")));
    assert_eq!(err.kind, K::Limit, "{err}");
    assert!(err.to_string().contains("level 2 is outside"), "{err}");
}

#[test]
fn a_probe_pattern_with_a_drive_is_a_contradiction() {
    let err = Fixture::new().error(&base_with(WHITE, &PROBE.replace("probe_level = 0", "probe_level = 0\ndrive = [1.0, 1.0, 1.0]")));
    assert_eq!(err.kind, K::Contradiction, "{err}");
}

#[test]
fn weights_that_leave_the_black_light_in_h_are_refused() {
    let err = Fixture::new().error(&base_with(WHITE, &PROBE.replace("weight = 1.0", "weight = 2.0")));
    assert_eq!(err.kind, K::Contradiction, "{err}");
    assert!(err.to_string().contains("sum to 1"), "{err}");
}

#[test]
fn a_missing_probe_file_names_it() {
    let err = Fixture::new().error(&base_with(WHITE, &PROBE.replace("\"sky\"", "\"courtyard.exr\"")));
    assert_eq!(err.kind, K::MissingFile, "{err}");
    assert!(err.to_string().contains("courtyard.exr"), "{err}");
}

#[test]
fn bad_levels_and_scales_are_refused() {
    let fx = Fixture::new();
    assert_eq!(fx.error(&base_with(WHITE, &PROBE.replace("levels = [-1, 1]", "levels = [2, -1]"))).kind, K::InvalidValue);
    assert_eq!(fx.error(&base_with(WHITE, &PROBE.replace("levels = [-1, 1]", "levels = [-1, 1]\nscale = -2.0"))).kind, K::InvalidValue);
}

#[test]
fn the_object_point_is_kept_and_a_far_or_non_finite_one_is_refused() {
    let fx = Fixture::new();
    let at = |p: &str| base_with(WHITE, &PROBE.replace("levels = [-1, 1]", &format!("levels = [-1, 1]\nobject_point_board_m = {p}")));
    let plan = fx.compile(&at("[0.0, 0.01, 0.12]"), true).expect("compiles");
    assert_eq!(plan.probe.unwrap().object_point_board_m, Some([0.0, 0.01, 0.12]));
    let err = fx.error(&at("[0.0, 0.0, 30.0]"));
    assert_eq!(err.kind, K::InvalidValue, "{err}");
    assert!(err.to_string().contains("object_point_board_m"), "{err}");
    assert_eq!(fx.error(&at("[0.0, nan, 0.1]")).kind, K::InvalidValue);
}
