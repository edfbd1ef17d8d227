use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

use super::*;
use crate::design::{all_regions_per_level_design, one_at_a_time_design, DesignFrame};
use crate::unknowns::UnknownSpace;

fn noise() -> NoiseModel {
    NoiseModel {
        dark_current_e_per_s: 3.0,
        read_noise_e: 5.0,
        electrons_per_count: 2.0,
        full_well_e: 10_000.0,
        max_exposure_secs: 1.0,
        full_well_fill_fraction: 0.8,
    }
}

fn sample(rates: &[f64], black: f64) -> PixelSample {
    PixelSample {
        component_rates_e_per_s: rates.to_vec(),
        black_rate_e_per_s: black,
    }
}

#[test]
fn one_frame_and_one_black_frame_by_hand() {
    let space = UnknownSpace::new(1, 1, 1).unwrap();
    let target = HdrTarget::new(space, &[2.0]).unwrap(); // c = 10/2 = 5
    let design = Design {
        name: "hand".into(),
        frames: vec![
            DesignFrame {
                level_of_region: vec![Some(1)],
                exposure_secs: 0.5,
            },
            DesignFrame::black(1, 0.25),
        ],
    };
    let n = noise();
    let prediction = predict(&design, &target, &n, &[sample(&[100.0], 10.0)]).unwrap();
    let additive = 25.0 + 4.0 / 12.0;
    let lit_var = (0.5 * (100.0 + 10.0 + 3.0) + additive) / 0.25;
    let black_var = (0.25 * (10.0 + 3.0) + additive) / 0.0625;
    assert!((prediction.weights[0] - 5.0).abs() < 1e-12);
    assert!((prediction.weights[1] + 5.0).abs() < 1e-12);
    let expected = 25.0 * (lit_var + black_var);
    assert!((prediction.var_h_pooled - expected).abs() < 1e-9 * expected);
    assert_eq!(prediction.black_frames_recommended, 10.0);
}

#[test]
fn exposures_are_cut_for_the_brightest_sample() {
    let space = UnknownSpace::new(2, 0, 0).unwrap();
    let target = HdrTarget::new(space, &[1.0, 1.0]).unwrap();
    let mut design = all_regions_per_level_design(&space, 2.0).unwrap();
    design.frames.push(DesignFrame::black(2, 1.0));
    let samples = [
        sample(&[1_000.0, 19_000.0], 100.0),
        sample(&[5.0, 5.0], 1.0),
    ];
    let prediction = predict(&design, &target, &noise(), &samples).unwrap();
    // 0.8 · 10 000 e / (20 000 + 100 + 3) e/s.
    assert!((prediction.exposures_secs[0] - 8_000.0 / 20_103.0).abs() < 1e-12);
    // The black frame is limited by the camera's maximum instead.
    assert_eq!(prediction.exposures_secs[1], 1.0);
}

#[test]
fn all_regions_needs_equal_full_scales() {
    let space = UnknownSpace::new(3, 0, 1).unwrap();
    let mut design = all_regions_per_level_design(&space, 1.0).unwrap();
    design.frames.push(DesignFrame::black(3, 1.0));
    let samples = [sample(&[1.0; 6], 0.5)];
    let equal = HdrTarget::new(space, &[1.0, 1.0, 1.0]).unwrap();
    assert!(predict(&design, &equal, &noise(), &samples).is_ok());
    let unequal = HdrTarget::new(space, &[1.0, 2.0, 1.0]).unwrap();
    assert!(matches!(
        predict(&design, &unequal, &noise(), &samples),
        Err(PredictionError::Infeasible { .. })
    ));
}

#[test]
fn black_light_without_black_frames_is_refused() {
    let space = UnknownSpace::new(2, 0, 0).unwrap();
    let target = HdrTarget::new(space, &[1.0, 1.0]).unwrap();
    let design = one_at_a_time_design(&space, 1.0).unwrap();
    assert!(matches!(
        predict(&design, &target, &noise(), &[sample(&[1.0, 1.0], 0.5)]),
        Err(PredictionError::NoBlackFrames { sample: 0, .. })
    ));
    assert!(predict(&design, &target, &noise(), &[sample(&[1.0, 1.0], 0.0)]).is_ok());
}

/// Independent reference for a full-column-rank design: `w = Σ⁻¹W̃(W̃ᵀΣ⁻¹W̃)⁻¹c` with
/// explicit inverses, and `var(H)` as `wᵀΣ_p w` over all frames with the black frames'
/// own variances.
fn reference_var_h(
    design: &Design,
    target: &HdrTarget,
    n: &NoiseModel,
    samples: &[PixelSample],
) -> (f64, DVector<f64>) {
    let prediction = predict(design, target, n, samples).unwrap();
    let matrix = design.matrix(target.space()).unwrap();
    let frames = design.frames.len();
    let black: Vec<usize> = (0..frames)
        .filter(|&j| design.frames[j].is_black())
        .collect();
    let lit: Vec<usize> = (0..frames)
        .filter(|&j| !design.frames[j].is_black())
        .collect();
    let var_of = |p: usize, j: usize| {
        let light: f64 = (0..matrix.ncols())
            .map(|u| matrix[(j, u)] * samples[p].component_rates_e_per_s[u])
            .sum::<f64>()
            + samples[p].black_rate_e_per_s;
        n.rate_variance(light, prediction.exposures_secs[j])
    };
    let nb = black.len() as f64;
    let mean_black: f64 = (0..samples.len())
        .map(|p| black.iter().map(|&k| var_of(p, k)).sum::<f64>() / nb / nb)
        .sum::<f64>()
        / samples.len() as f64;
    let sigma = DMatrix::from_fn(lit.len(), lit.len(), |a, b| {
        let diag = if a == b {
            (0..samples.len()).map(|p| var_of(p, lit[a])).sum::<f64>() / samples.len() as f64
        } else {
            0.0
        };
        diag + mean_black
    });
    let w_lit = DMatrix::from_fn(lit.len(), matrix.ncols(), |a, u| matrix[(lit[a], u)]);
    let sigma_inv = sigma.try_inverse().unwrap();
    let info = w_lit.transpose() * &sigma_inv * &w_lit;
    let weights = &sigma_inv * &w_lit * info.try_inverse().unwrap() * target.coefficients();
    let mut all = DVector::zeros(frames);
    for (a, &j) in lit.iter().enumerate() {
        all[j] = weights[a];
    }
    for &k in &black {
        all[k] = -weights.sum() / nb;
    }
    let pooled = (0..samples.len())
        .map(|p| {
            (0..frames)
                .map(|j| all[j] * all[j] * var_of(p, j))
                .sum::<f64>()
        })
        .sum::<f64>()
        / samples.len() as f64;
    (pooled, all)
}

fn random_problem() -> impl Strategy<Value = (Design, HdrTarget, Vec<PixelSample>)> {
    (2usize..4, 1usize..3).prop_flat_map(|(regions, levels)| {
        let unknowns = regions * levels;
        let frame = (
            prop::collection::vec(prop::option::of(0..levels as i32), regions),
            0.2f64..1.0,
        );
        (
            prop::collection::vec(frame, unknowns + 1..unknowns + 6),
            1usize..4,
            prop::collection::vec(0.5f64..3.0, regions),
            prop::collection::vec(
                (prop::collection::vec(0.0f64..500.0, unknowns), 0.0f64..50.0),
                1..4,
            ),
        )
            .prop_map(move |(frames, black, scales, samples)| {
                let space = UnknownSpace::new(regions, 0, levels as i32 - 1).unwrap();
                let mut frames: Vec<DesignFrame> = frames
                    .into_iter()
                    .map(|(level_of_region, exposure_secs)| DesignFrame {
                        level_of_region,
                        exposure_secs,
                    })
                    .collect();
                frames.extend((0..black).map(|_| DesignFrame::black(regions, 1.0)));
                let samples = samples.into_iter().map(|(r, b)| sample(&r, b)).collect();
                (
                    Design {
                        name: "random".into(),
                        frames,
                    },
                    HdrTarget::new(space, &scales).unwrap(),
                    samples,
                )
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Where the design separates every unknown, the KKT/pseudo-inverse weights equal
    /// the textbook GLS weights, satisfy `W̃ᵀw = c`, and give the same `var(H)`.
    #[test]
    fn weights_match_the_gls_reference((design, target, samples) in random_problem()) {
        let matrix = design.matrix(target.space()).unwrap();
        let lit: Vec<usize> = (0..design.frames.len()).filter(|&j| !design.frames[j].is_black()).collect();
        // A design of black frames only separates nothing (and an empty matrix has no SVD).
        prop_assume!(!lit.is_empty());
        let w_lit = DMatrix::from_fn(lit.len(), matrix.ncols(), |a, u| matrix[(lit[a], u)]);
        prop_assume!(w_lit.clone().svd(false, false).rank(1e-9) == matrix.ncols());
        let prediction = predict(&design, &target, &noise(), &samples).unwrap();
        let (reference_pooled, reference_weights) = reference_var_h(&design, &target, &noise(), &samples);
        prop_assert!((prediction.var_h_pooled - reference_pooled).abs() <= 1e-7 * reference_pooled);
        let scale = reference_weights.amax();
        prop_assert!((&prediction.weights - &reference_weights).amax() <= 1e-7 * scale);
        let made = matrix.transpose() * &prediction.weights;
        for u in 0..matrix.ncols() {
            let c = target.coefficients()[u];
            prop_assert!((made[u] - c).abs() <= 1e-8 * c.abs());
        }
        prop_assert!(prediction.weights.sum().abs() <= 1e-9 * scale * design.frames.len() as f64);
    }

    /// Optimality without full rank: moving the weights along the null space of `W̃ᵀ`
    /// (which keeps `W̃ᵀw = c`) never lowers the pooled variance.
    #[test]
    fn no_feasible_perturbation_does_better(
        (design, target, samples) in random_problem(),
        direction in prop::collection::vec(-1.0f64..1.0, 16),
        step in 0.01f64..0.3,
    ) {
        let Ok(prediction) = predict(&design, &target, &noise(), &samples) else { return Ok(()) };
        let matrix = design.matrix(target.space()).unwrap();
        let lit: Vec<usize> = (0..design.frames.len()).filter(|&j| !design.frames[j].is_black()).collect();
        let w_lit = DMatrix::from_fn(lit.len(), matrix.ncols(), |a, u| matrix[(lit[a], u)]);
        // Project a random direction onto the null space of W̃_litᵀ: remove its
        // components along an orthonormal basis of W̃_lit's columns (Gram–Schmidt twice).
        let d = DVector::from_fn(lit.len(), |a, _| direction[a % direction.len()]);
        let mut basis: Vec<DVector<f64>> = Vec::new();
        for column in w_lit.column_iter() {
            let mut q = column.clone_owned();
            for _ in 0..2 {
                for e in &basis { q -= e * e.dot(&q); }
            }
            if q.norm() > 1e-9 { basis.push(q.normalize()); }
        }
        let mut null = d.clone();
        for _ in 0..2 {
            for e in &basis { null -= e * e.dot(&null); }
        }
        prop_assume!(null.norm() > 1e-6);
        let mut perturbed = DVector::zeros(design.frames.len());
        let lit_w: DVector<f64> = DVector::from_iterator(lit.len(), lit.iter().map(|&j| prediction.weights[j]));
        let new_lit = &lit_w + null.normalize() * step * lit_w.amax().max(1.0);
        for (a, &j) in lit.iter().enumerate() { perturbed[j] = new_lit[a]; }
        let black: Vec<usize> = (0..design.frames.len()).filter(|&j| design.frames[j].is_black()).collect();
        for &k in &black { perturbed[k] = -new_lit.sum() / black.len() as f64; }
        let var_with = |w: &DVector<f64>| -> f64 {
            (0..samples.len()).map(|p| (0..design.frames.len()).map(|j| {
                let light: f64 = (0..matrix.ncols()).map(|u| matrix[(j, u)] * samples[p].component_rates_e_per_s[u]).sum::<f64>()
                    + samples[p].black_rate_e_per_s;
                w[j] * w[j] * noise().rate_variance(light, prediction.exposures_secs[j])
            }).sum::<f64>()).sum::<f64>() / samples.len() as f64
        };
        prop_assert!((var_with(&prediction.weights) - prediction.var_h_pooled).abs() <= 1e-8 * prediction.var_h_pooled);
        prop_assert!(var_with(&perturbed) >= prediction.var_h_pooled * (1.0 - 1e-9));
    }
}

/// One frame per unknown plus N black frames: each component is `a_u − black`, so its
/// variance is the frame's own plus the black estimate's `Σ_k σ²_k / N²`.
#[test]
fn component_variances_include_the_shared_black_estimate() {
    let space = UnknownSpace::new(2, 0, 0).unwrap();
    let target = HdrTarget::new(space, &[1.0, 1.0]).unwrap();
    let mut design = one_at_a_time_design(&space, 1.0).unwrap();
    design.frames.push(DesignFrame::black(2, 0.5));
    design.frames.push(DesignFrame::black(2, 1.0));
    let n = noise();
    let s = sample(&[200.0, 50.0], 8.0);
    let variances = component_variances(&design, &target, &n, std::slice::from_ref(&s)).unwrap();
    let black = (n.rate_variance(8.0, 0.5) + n.rate_variance(8.0, 1.0)) / 4.0;
    for (u, rate) in [200.0, 50.0].iter().enumerate() {
        let expected = n.rate_variance(rate + 8.0, 1.0) + black;
        assert!((variances[0][u] - expected).abs() < 1e-9 * expected);
    }
    // All regions together cannot separate the two components.
    let together = crate::design::all_regions_per_level_design(&space, 1.0).unwrap();
    assert!(matches!(
        component_variances(&together, &target, &n, &[sample(&[1.0, 1.0], 0.0)]),
        Err(PredictionError::NotIdentifiable { .. })
    ));
}
