//! The seed's block S-matrix scheme: its per-component gain `(m+1)/(2√m)` under read
//! noise, below 1 under photon noise, and how it loses to all regions per level for `H`
//! (image-formation.md: 3–4× at m = 7–31).

use vilcap_multiplex::{
    all_regions_per_level_design, component_variances, frame_budget_variants, one_at_a_time_design,
    predict, seed_s_matrix_design, HdrTarget, NoiseModel, PixelSample, UnknownSpace,
};

fn noise(read_noise_e: f64) -> NoiseModel {
    NoiseModel {
        dark_current_e_per_s: 0.0,
        read_noise_e,
        // Quantisation is additive and independent too; keep it negligible so that the
        // photon-noise case is pure.
        electrons_per_count: 1e-6,
        full_well_e: 1e12,
        max_exposure_secs: 1.0,
        full_well_fill_fraction: 0.8,
    }
}

fn dark_sample(space: &UnknownSpace, rate: f64) -> PixelSample {
    PixelSample {
        component_rates_e_per_s: vec![rate; space.unknown_count()],
        black_rate_e_per_s: 0.0,
    }
}

/// `√(mean var one-at-a-time / mean var seed)`, both with `m·h` frames.
fn component_gain(m: usize, levels: (i32, i32), read_noise_e: f64, rate: f64) -> f64 {
    let space = UnknownSpace::new(m, levels.0, levels.1).unwrap();
    let target = HdrTarget::new(space, &vec![1.0; m]).unwrap();
    let samples = [dark_sample(&space, rate)];
    let seed = seed_s_matrix_design(&space, m, 1.0).unwrap();
    let one = one_at_a_time_design(&space, 1.0).unwrap();
    assert_eq!(seed.frames.len(), one.frames.len());
    let mean = |v: &nalgebra::DVector<f64>| v.sum() / v.len() as f64;
    let seed_var =
        mean(&component_variances(&seed, &target, &noise(read_noise_e), &samples).unwrap()[0]);
    let one_var =
        mean(&component_variances(&one, &target, &noise(read_noise_e), &samples).unwrap()[0]);
    (one_var / seed_var).sqrt()
}

#[test]
fn per_component_gain_under_read_noise_is_the_s_matrix_gain() {
    for (m, levels) in [
        (3, (0, 1)),
        (7, (0, 1)),
        (7, (-2, 3)),
        (11, (0, 2)),
        (15, (0, 1)),
    ] {
        let gain = component_gain(m, levels, 10.0, 0.0);
        let expected = (m as f64 + 1.0) / (2.0 * (m as f64).sqrt());
        println!("m = {m}, levels {levels:?}: component gain {gain:.6} (expected {expected:.6})");
        assert!(
            (gain - expected).abs() < 1e-9,
            "m = {m}: {gain} vs {expected}"
        );
    }
}

#[test]
fn per_component_gain_under_photon_noise_falls_below_one() {
    for m in [3usize, 7, 11] {
        let gain = component_gain(m, (0, 1), 0.0, 1000.0);
        // Each frame collects (m+1)/2 components' shot noise: gain √((m+1)/(2m)).
        let expected = ((m as f64 + 1.0) / (2.0 * m as f64)).sqrt();
        println!("m = {m}: photon-noise component gain {gain:.6} (expected {expected:.6})");
        assert!((gain - expected).abs() < 1e-6);
        assert!(gain < 1.0);
    }
}

/// var(H) of the seed scheme over var(H) of all regions per level (repeated m times),
/// at an equal budget of `m·h` frames, under read noise σ = 10 e.
fn h_variance_ratio(m: usize, levels: (i32, i32)) -> (f64, f64, f64) {
    let space = UnknownSpace::new(m, levels.0, levels.1).unwrap();
    let target = HdrTarget::new(space, &vec![1.0; m]).unwrap();
    let samples = [dark_sample(&space, 0.0)];
    let n = noise(10.0);
    let seed = seed_s_matrix_design(&space, m, 1.0).unwrap();
    let all_unit = all_regions_per_level_design(&space, 1.0).unwrap();
    let all = frame_budget_variants(&all_unit, seed.frames.len(), 0, 1.0)
        .unwrap()
        .pop()
        .unwrap();
    assert_eq!(all.frames.len(), seed.frames.len());
    assert_eq!(all.black_frame_count(), 0);
    let seed_var = predict(&seed, &target, &n, &samples).unwrap().var_h_pooled;
    let all_var = predict(&all, &target, &n, &samples).unwrap().var_h_pooled;

    // Closed forms: all regions, level L measured m times: σ² Σ_L c_L² / m. Seed: block b
    // is an S-matrix over c_b = (10^{L(b,l)})_l with (SᵀS)⁻¹ = 4/(m+1) (I − J/(m+1)).
    let sigma2 = n.additive_variance_e2();
    let level_values: Vec<f64> = space.levels().map(|l| 10f64.powi(l)).collect();
    let h = level_values.len();
    let all_closed = sigma2 * level_values.iter().map(|c| c * c).sum::<f64>() / m as f64;
    let seed_closed = sigma2
        * (0..h)
            .map(|b| {
                let c_b: Vec<f64> = (0..m).map(|l| level_values[(b + l) % h]).collect();
                let norm2: f64 = c_b.iter().map(|c| c * c).sum();
                let sum: f64 = c_b.iter().sum();
                4.0 / (m as f64 + 1.0) * (norm2 - sum * sum / (m as f64 + 1.0))
            })
            .sum::<f64>();
    assert!(
        (all_var - all_closed).abs() < 1e-9 * all_closed,
        "{all_var} vs {all_closed}"
    );
    assert!(
        (seed_var - seed_closed).abs() < 1e-9 * seed_closed,
        "{seed_var} vs {seed_closed}"
    );
    (seed_var / all_var, seed_var, all_var)
}

#[test]
fn all_regions_beats_the_seed_scheme_for_h_under_read_noise() {
    for m in [7usize, 15, 31] {
        let (ratio, seed_var, all_var) = h_variance_ratio(m, (0, 0));
        let expected = 4.0 * (m * m) as f64 / ((m + 1) * (m + 1)) as f64;
        println!("one level, m = {m}: var(H) seed {seed_var:.4} / all {all_var:.4} = {ratio:.4}");
        assert!((ratio - expected).abs() < 1e-9);
        assert!((3.0..4.0).contains(&ratio));
    }
    for m in [7usize, 11] {
        let (ratio, _, _) = h_variance_ratio(m, (-2, 3));
        println!("levels −2..=3, m = {m}: var(H) seed / all = {ratio:.4}");
        assert!(ratio > 1.0);
    }
}
