use super::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_1_SQRT_2;

/// A glossy-looking function of the view: a broad term plus a lobe.
fn truth(d: [f64; 3]) -> [f64; 3] {
    let lobe_axis = [0.3f64, 0.2, 0.933];
    let c = (d[0] * lobe_axis[0] + d[1] * lobe_axis[1] + d[2] * lobe_axis[2]).max(0.0);
    let v = 0.3 + 0.2 * d[2] + 0.5 * c.powi(8);
    [v, 0.8 * v, 0.6 * v]
}

fn random_directions(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| direction_from_disk([rng.random_range(-1.0..1.0) * FRAC_1_SQRT_2, rng.random_range(-1.0..1.0) * FRAC_1_SQRT_2])).collect()
}

fn rel_error(mut eval: impl FnMut([f64; 3]) -> Option<[f64; 3]>, dirs: &[[f64; 3]]) -> f64 {
    let (mut e2, mut y2) = (0.0, 0.0);
    for d in dirs {
        let y = truth(*d);
        let p = eval(*d).unwrap_or([0.0; 3]);
        for c in 0..3 {
            e2 += (p[c] - y[c]).powi(2);
            y2 += y[c] * y[c];
        }
    }
    (e2 / y2).sqrt()
}

#[test]
fn the_disk_map_is_a_bijection_on_the_hemisphere() {
    for d in random_directions(200, 1) {
        let p = disk_from_direction(d).unwrap();
        let back = direction_from_disk(p);
        for c in 0..3 {
            assert!((back[c] - d[c]).abs() < 1e-9, "{d:?} → {p:?} → {back:?}");
        }
    }
    assert!(disk_from_direction([0.0, 0.0, -1.0]).is_none(), "below the surface");
}

#[test]
fn wendland_is_one_at_the_centre_and_zero_at_the_support() {
    assert_eq!(wendland_c2(0.0, 0.5), 1.0);
    assert_eq!(wendland_c2(0.5, 0.5), 0.0);
    assert!(wendland_c2(0.25, 0.5) > 0.0 && wendland_c2(0.25, 0.5) < 1.0);
}

#[test]
fn every_layout_covers_the_disk() {
    for layout in [
        Layout::Grid { per_diameter: 8 },
        Layout::ConcentricDisk { rings: 4 },
        Layout::JitteredGrid { per_diameter: 8, seed: 2 },
        Layout::JitteredConcentricDisk { rings: 4, seed: 2 },
    ] {
        let c = centres(layout).unwrap();
        let s = layout.spacing();
        for d in random_directions(300, 3) {
            let p = disk_from_direction(d).unwrap();
            let nearest = c.iter().map(|q| ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt()).fold(f64::INFINITY, f64::min);
            assert!(nearest < 1.2 * s, "{} leaves {p:?} {nearest} from any centre", layout.name());
        }
    }
}

#[test]
fn streamed_samples_fit_a_smooth_function_and_quadratic_beats_linear() {
    let train = random_directions(400, 4);
    let held_out = random_directions(200, 5);
    let mut errors = Vec::new();
    for basis in [Basis::Linear, Basis::Quadratic] {
        let layout = Layout::ConcentricDisk { rings: 3 };
        let mut fit = PointFit::new(PointFitConfig { basis, support: 2.0 * layout.spacing(), centres: centres(layout).unwrap() }).unwrap();
        for d in &train {
            fit.add(*d, truth(*d), 1.0).unwrap();
        }
        errors.push(rel_error(|d| fit.eval(d), &held_out));
    }
    assert!(errors[1] < 0.03, "quadratic held-out error {}", errors[1]);
    assert!(errors[1] < errors[0], "quadratic {} vs linear {}", errors[1], errors[0]);
}

#[test]
fn adaptive_refines_only_where_needed_and_matches_hierarchical() {
    let train = random_directions(600, 6);
    let held_out = random_directions(200, 7);
    let base = AdaptiveConfig { basis: Basis::Quadratic, max_depth: 3, support_over_half_diagonal: 1.5, split_tolerance_rel: None, min_samples: 12 };
    let mut hier = QuadtreeFit::new(base).unwrap();
    let mut adaptive = QuadtreeFit::new(AdaptiveConfig { split_tolerance_rel: Some(0.01), ..base }).unwrap();
    for d in &train {
        hier.add(*d, truth(*d), 1.0).unwrap();
        adaptive.add(*d, truth(*d), 1.0).unwrap();
    }
    let (eh, ea) = (rel_error(|d| hier.eval(d), &held_out), rel_error(|d| adaptive.eval(d), &held_out));
    assert!(eh < 0.03 && ea < 0.03, "hierarchical {eh}, adaptive {ea}");
    assert!(adaptive.cell_count() < hier.cell_count(), "adaptive {} cells, hierarchical {}", adaptive.cell_count(), hier.cell_count());
}

#[test]
fn bad_samples_are_refused() {
    let layout = Layout::Grid { per_diameter: 4 };
    let mut fit = PointFit::new(PointFitConfig { basis: Basis::Linear, support: 0.8, centres: centres(layout).unwrap() }).unwrap();
    assert!(matches!(fit.add([0.0, 0.0, -1.0], [1.0; 3], 1.0), Err(WlsError::Direction(_))));
    assert!(matches!(fit.add([0.0, 0.0, 1.0], [f64::NAN, 0.0, 0.0], 1.0), Err(WlsError::Value(_))));
    assert!(PointFit::new(PointFitConfig { basis: Basis::Linear, support: 0.0, centres: vec![[0.0, 0.0]] }).is_err());
    assert_eq!(fit.eval([0.0, 0.0, 1.0]), None, "no data yet: no answer, not zero");
}
