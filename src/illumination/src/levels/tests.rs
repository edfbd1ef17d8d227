use super::*;

fn knee() -> Showable {
    Showable::gamma_with_knee(2.2, 0.06)
}

#[test]
fn every_value_up_to_the_capacity_reconstructs_within_one_local_step() {
    let range = LevelRange::new(-2, 3).unwrap();
    let scan = split_max_error_local_steps(&range, &knee(), 2000);
    assert!(scan.values_tried > 50_000);
    assert!(scan.max_error_local_steps <= 1.0, "{scan:?}");
    // The bound is tight, not vacuous: some value is more than half a step off.
    assert!(scan.max_error_local_steps > 0.5, "{scan:?}");
}

#[test]
fn a_value_starts_at_its_own_level_and_shows_its_bulk_there() {
    let range = LevelRange::new(-2, 3).unwrap();
    let s = knee();
    let split = split_primary(1.5f64, 0, &range, &s);
    // Own level: the lowest with 1.5 ≤ 10^L is L = 1; nothing above it.
    assert_eq!(split.drive_at(&range, 2), 0);
    assert_eq!(split.drive_at(&range, 3), 0);
    let shown_at_own = 10.0 * f64::from(s.value(0, split.drive_at(&range, 1)));
    assert!(shown_at_own <= 1.5 && shown_at_own > 1.3, "{shown_at_own}");
    assert!(!split.clipped && !split.out_of_gamut);
}

#[test]
fn top_down_puts_the_value_at_the_knee_of_the_top_level() {
    let range = LevelRange::new(-2, 3).unwrap();
    let s = knee();
    let top_down = split_primary_top_down(1.5f64, 0, &range, &s);
    // 1.5 / 1000 is deep in the knee (below drive 15/255): the top level shows it there, and
    // carries most of the value (1.5 in 10^3 units sits where a drive step is tiny).
    let k = top_down.drive_at(&range, 3);
    assert!(k > 0 && k < 16, "{k}");
    assert!(1000.0 * f64::from(s.value(0, k)) > 0.5, "{k}");
}

#[test]
fn negative_and_non_finite_values_are_out_of_gamut_and_show_nothing() {
    let range = LevelRange::new(-1, 1).unwrap();
    for q in [-0.5f32, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let split = split_primary(q, 1, &range, &knee());
        assert!(split.out_of_gamut, "{q}");
        assert!(split.drive.iter().all(|k| *k == 0), "{q}");
    }
    assert!(!split_primary(0.0f32, 1, &range, &knee()).out_of_gamut);
}

#[test]
fn values_beyond_the_capacity_show_full_drive_everywhere_and_are_counted() {
    let range = LevelRange::new(-1, 1).unwrap();
    let split = split_primary(20.0f64, 2, &range, &knee());
    assert!(split.clipped);
    assert_eq!(&split.drive[..3], &[255, 255, 255]);
    let mut counts = SplitCounts::default();
    counts.add(2, &split);
    assert_eq!(counts.clipped, [0, 0, 1]);
    // Exactly the capacity is not clipped.
    assert!(!split_primary(11.1f64, 2, &range, &knee()).clipped);
}

#[test]
fn the_showable_table_is_relative_to_black_and_its_floor_is_exact() {
    let s = knee();
    for primary in 0..3 {
        assert_eq!(s.value(primary, 0), 0.0);
        assert_eq!(s.value(primary, 255), 1.0);
        for k in 0..=255u8 {
            let v = s.value(primary, k);
            // The floor of a shown value is that drive (or a flat step's upper end).
            assert_eq!(s.value(primary, s.floor_index(primary, v)), v);
            if k < 255 && s.value(primary, k + 1) > v {
                let just_below_next = f32::from_bits(s.value(primary, k + 1).to_bits() - 1);
                assert_eq!(s.floor_index(primary, just_below_next), k);
            }
        }
    }
}

#[test]
fn level_ranges_are_checked() {
    assert!(LevelRange::new(3, -2).is_err());
    assert!(LevelRange::new(-10, 10).is_err());
    let r = LevelRange::new(-2, 3).unwrap();
    assert_eq!(r.count(), 6);
    assert!((r.capacity() - 1111.11).abs() < 1e-9);
}

#[test]
fn f32_and_f64_splits_agree_on_the_levels_near_the_value() {
    let range = LevelRange::new(-2, 3).unwrap();
    let s = knee();
    for i in 0..2000 {
        let q = 10f64.powf(-4.0 + 7.0 * i as f64 / 2000.0);
        let (a, b) = (split_primary(q as f32, 1, &range, &s), split_primary(q, 1, &range, &s));
        let own = own_level(q, &range);
        // The own level and the next two down agree within a step; below that f32's
        // rounding may differ (documented in split.rs).
        for level in (own - 2).max(range.min)..=own {
            let (ka, kb) = (a.drive_at(&range, level), b.drive_at(&range, level));
            assert!((i32::from(ka) - i32::from(kb)).abs() <= 1, "q {q} level {level}: {ka} vs {kb}");
        }
    }
}
