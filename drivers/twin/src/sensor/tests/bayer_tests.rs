use super::super::{demosaic_bilinear, mosaic, BayerPattern, Image, SensorError, BLUE, GREEN, RED};
use proptest::prelude::*;

#[test]
fn rggb_layout_is_as_documented() {
    let p = BayerPattern::Rggb;
    assert_eq!(p.channel_at(0, 0), RED);
    assert_eq!(p.channel_at(1, 0), GREEN);
    assert_eq!(p.channel_at(0, 1), GREEN);
    assert_eq!(p.channel_at(1, 1), BLUE);
    assert_eq!(p.channel_at(4, 6), RED);
    assert_eq!(p.channel_at(5, 7), BLUE);
}

#[test]
fn mosaic_keeps_each_photosites_channel() {
    let rgb = Image::filled(4, 4, [10.0, 20.0, 30.0]).unwrap();
    let m = mosaic(&rgb).unwrap();
    assert_eq!(&m.pixels()[..4], &[10.0, 20.0, 10.0, 20.0]); // row 0: R G R G
    assert_eq!(&m.pixels()[4..8], &[20.0, 30.0, 20.0, 30.0]); // row 1: G B G B
}

#[test]
fn demosaic_of_a_rounded_uniform_colour_returns_it_within_rounding() {
    let colour = [1234.4, 2000.6, 517.2];
    let m = mosaic(&Image::filled(9, 7, colour).unwrap()).unwrap();
    let rounded = Image::new(9, 7, m.pixels().iter().map(|v| v.round()).collect()).unwrap();
    for px in demosaic_bilinear(&rounded).unwrap().pixels() {
        for c in 0..3 {
            assert!((px[c] - colour[c]).abs() <= 0.5, "{px:?} vs {colour:?}");
        }
    }
}

#[test]
fn demosaic_interpolates_a_horizontal_ramp_exactly_inside() {
    // Bilinear is exact on a linear ramp away from the edges: a real test of the
    // neighbour choice, which a uniform colour cannot catch.
    let rgb = Image::new(8, 6, (0..48).map(|i| { let x = (i % 8) as f64; [x, 2.0 * x, 3.0 * x] }).collect()).unwrap();
    let out = demosaic_bilinear(&mosaic(&rgb).unwrap()).unwrap();
    for y in 1..5 {
        for x in 1..7 {
            let got = out.get(x, y).unwrap();
            let want = rgb.get(x, y).unwrap();
            for c in 0..3 {
                assert!((got[c] - want[c]).abs() < 1e-12, "({x},{y}) ch {c}: {got:?} vs {want:?}");
            }
        }
    }
}

#[test]
fn demosaic_refuses_a_single_row() {
    let one_row = Image::filled(8, 1, 1.0).unwrap();
    assert!(matches!(demosaic_bilinear(&one_row), Err(SensorError::TooSmallToDemosaic { .. })));
}

proptest! {
    #[test]
    fn uniform_colour_survives_any_size(w in 2u32..12, h in 2u32..12, r in 0.0f64..1e4, g in 0.0f64..1e4, b in 0.0f64..1e4) {
        let out = demosaic_bilinear(&mosaic(&Image::filled(w, h, [r, g, b]).unwrap()).unwrap()).unwrap();
        for px in out.pixels() {
            prop_assert!((px[0] - r).abs() < 1e-9 && (px[1] - g).abs() < 1e-9 && (px[2] - b).abs() < 1e-9);
        }
    }
}
