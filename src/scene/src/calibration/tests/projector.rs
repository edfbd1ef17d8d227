use super::fixture::*;
use crate::calibration::*;

#[test]
fn the_inverse_round_trips_within_the_tables_resolution() {
    let g = projector_response();
    for k in 0..=255u8 {
        let value = g.level(Channel::Red, k);
        let d = g.inverse(Channel::Red, value);
        assert!(!d.clipped);
        assert!((d.drive * 255.0 - k as f64).abs() < 1e-9, "k {k}: drive {}", d.drive * 255.0);
    }
    for i in 0..1000 {
        let drive = i as f64 / 999.0;
        let back = g.inverse(Channel::Blue, g.forward(Channel::Blue, drive)).drive;
        assert!((back - drive).abs() < 1e-9 / 255.0 + 1e-12, "{drive} -> {back}");
    }
}

#[test]
fn out_of_range_values_clip_and_say_so() {
    let g = projector_response();
    assert_eq!(g.inverse(Channel::Green, 0.0), Drive { drive: 0.0, clipped: true });
    assert_eq!(g.inverse(Channel::Green, 5.0), Drive { drive: 1.0, clipped: true });
    assert!(!g.inverse(Channel::Green, g.level(Channel::Green, 255)).clipped);
}

#[test]
fn a_flat_step_inverts_to_its_lowest_drive_and_floor_level_rounds_down() {
    let mut g = projector_response();
    for k in 0..10 {
        g.red_rel[k] = 0.002;
    }
    assert!(g.validate().is_ok(), "flat knee is allowed");
    assert_eq!(g.inverse(Channel::Red, 0.002).drive, 0.0);
    let between = (g.level(Channel::Red, 40) + g.level(Channel::Red, 41)) / 2.0;
    assert_eq!(g.floor_level(Channel::Red, between), Some(40));
    assert_eq!(g.floor_level(Channel::Red, 0.0), None);
}

#[test]
fn a_table_of_the_wrong_length_is_refused() {
    let mut g = projector_response();
    g.blue_rel.pop();
    let f = g.validate().unwrap_err();
    assert_eq!(f.field(), "blue_rel");
    assert!(f.reason.contains("256"));
}
