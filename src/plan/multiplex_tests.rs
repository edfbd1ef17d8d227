//! The `[multiplex]` table: what compiles, and each refusal naming its key.

use super::test_fixture::{Fixture, BASE};
use vilcap_scene::InputErrorKind as K;

const MULTIPLEX: &str = "[probe]\nsource = \"sky\"\nlevels = [-1, 1]\n\n[multiplex]\nregions = [2, 2]\nframes = 16\nexposure_secs = 0.5\n";

/// The base sequence with its patterns replaced by `table`.
fn multiplexed(table: &str) -> String {
    let (start, end) = (BASE.find("[[patterns]]").unwrap(), BASE.find("[[segments]]").unwrap());
    format!("{}{table}\n{}", &BASE[..start], &BASE[end..])
}

#[test]
fn a_multiplex_table_compiles_to_its_frame_slots() {
    let plan = Fixture::new().compile(&multiplexed(MULTIPLEX), true).expect("compiles");
    let m = plan.multiplex.as_ref().expect("the plan keeps [multiplex]");
    assert_eq!((m.columns, m.rows, m.frames, m.min_black_frames, m.design.as_deref(), m.reference_albedo), (2, 2, 16, 2, None, 0.5));
    assert_eq!(plan.patterns.len(), 16);
    assert!(plan.patterns.iter().enumerate().all(|(k, p)| p.multiplex_frame == Some(k) && p.exposure_secs == 0.5 && p.probe_level.is_none()));
    // Every slot is shown, exposed and grabbed at every pose.
    assert_eq!(plan.totals.frames, plan.totals.poses * 16);
    let named = Fixture::new().compile(&multiplexed(&format!("{MULTIPLEX}design = \"seed-s-matrix\"\n")), true).unwrap();
    assert_eq!(named.multiplex.unwrap().design.as_deref(), Some("seed_s_matrix"));
    let text = crate::plan::summary(&plan);
    assert!(text.contains("multiplexed: 2 × 2 regions, 16 frames per pose"), "{text}");
}

#[test]
fn each_bad_key_is_refused_by_name() {
    let fx = Fixture::new();
    let cases = [
        ("regions = [2, 2]", "regions = [0, 2]", K::InvalidValue, "multiplex.regions"),
        ("regions = [2, 2]", "regions = [16, 8]", K::InvalidValue, "multiplex.regions"),
        ("frames = 16", "frames = 4", K::Contradiction, "multiplex.frames"),
        ("frames = 16", "frames = 2", K::InvalidValue, "multiplex.frames"),
        ("exposure_secs = 0.5", "exposure_secs = 50.0", K::Limit, "multiplex.exposure_secs"),
        ("frames = 16", "frames = 16\ndesign = \"best\"", K::InvalidValue, "multiplex.design"),
        ("frames = 16", "frames = 16\nmin_black_frames = 0", K::InvalidValue, "multiplex.min_black_frames"),
        ("frames = 16", "frames = 16\nreference_albedo = 1.5", K::InvalidValue, "multiplex.reference_albedo"),
    ];
    for (from, to, kind, field) in cases {
        let err = fx.error(&multiplexed(&MULTIPLEX.replace(from, to)));
        assert_eq!(err.kind, kind, "{to}: {err}");
        assert!(err.to_string().contains(field), "{to}: {err}");
    }
}

#[test]
fn multiplexing_needs_a_probe_and_no_patterns_of_its_own() {
    let fx = Fixture::new();
    let err = fx.error(&multiplexed(&MULTIPLEX.replace("[probe]\nsource = \"sky\"\nlevels = [-1, 1]\n", "")));
    assert_eq!(err.kind, K::Contradiction, "{err}");
    assert!(err.to_string().contains("no [probe]"), "{err}");
    let end = BASE.find("[[segments]]").unwrap();
    let err = fx.error(&format!("{}{MULTIPLEX}\n{}", &BASE[..end], &BASE[end..]));
    assert_eq!(err.kind, K::Contradiction, "{err}");
    assert!(err.to_string().contains("leave out [[patterns]]"), "{err}");
}
