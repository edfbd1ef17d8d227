//! The predicted per-pixel `var(H)` against the simulated one, and `H`'s mean against
//! the truth, for designs of every kind (square, repeated with black frames, c-optimal
//! with mixed exposures) in the three regimes.

use vilcap_multiplex::{predict, Design};

use crate::regimes::{best_of_each, highlight, photon_limited, read_limited, Regime};
use crate::simulator::{simulate, true_h};

const TRIALS: usize = 12_000;

fn check(regime: &Regime, designs: &[Design]) -> f64 {
    let mut worst = 0.0f64;
    for (d, design) in designs.iter().enumerate() {
        let prediction = predict(design, &regime.target, &regime.noise, &regime.samples).unwrap();
        // The first two samples: in the highlight regime, the highlight and a plain pixel.
        for p in 0..2 {
            let sample = &regime.samples[p];
            let measured = simulate(
                design,
                &prediction,
                &regime.target,
                &regime.noise,
                sample,
                TRIALS,
                77 + d as u64 * 13 + p as u64,
            );
            let predicted = prediction.var_h_per_sample[p];
            let relative = measured.variance / predicted - 1.0;
            worst = worst.max(relative.abs());
            assert!(
                relative.abs() < 4.0 * measured.variance_standard_error() / predicted
                    && relative.abs() < 0.05,
                "{} / {} / sample {p}: measured {:.4e}, predicted {predicted:.4e}",
                regime.name,
                design.name,
                measured.variance
            );
            let truth = true_h(&regime.target, sample);
            let mean_error = measured.mean - truth;
            assert!(
                mean_error.abs() < 4.5 * (predicted / TRIALS as f64).sqrt(),
                "{} / {}: H biased by {mean_error:.3e} (true {truth:.4e})",
                regime.name,
                design.name
            );
        }
    }
    worst
}

fn check_regime(regime: Regime) {
    let designs: Vec<Design> = best_of_each(&regime)
        .into_iter()
        .map(|r| r.design)
        .collect();
    let worst = check(&regime, &designs);
    println!(
        "{}: worst |measured/predicted − 1| = {:.2}%",
        regime.name,
        100.0 * worst
    );
}

#[test]
fn prediction_matches_simulation_read_limited() {
    check_regime(read_limited());
}

#[test]
fn prediction_matches_simulation_photon_limited() {
    check_regime(photon_limited());
}

#[test]
fn prediction_matches_simulation_highlight() {
    check_regime(highlight());
}

/// The same check with 200 000 trials per sample (about ±0.3 %): run with `--ignored`
/// when the noise model or the simulator changes.
#[test]
#[ignore]
fn long_simulation_of_every_regime() {
    for regime in [read_limited(), photon_limited(), highlight()] {
        for result in best_of_each(&regime) {
            let prediction = predict(
                &result.design,
                &regime.target,
                &regime.noise,
                &regime.samples,
            )
            .unwrap();
            for p in 0..2 {
                let measured = simulate(
                    &result.design,
                    &prediction,
                    &regime.target,
                    &regime.noise,
                    &regime.samples[p],
                    200_000,
                    5 + p as u64,
                );
                let predicted = prediction.var_h_per_sample[p];
                println!(
                    "{:>15} {:<55} sample {p}: {:+.2}% ± {:.2}%",
                    regime.name,
                    result.design.name,
                    100.0 * (measured.variance / predicted - 1.0),
                    100.0 * measured.variance_standard_error() / predicted
                );
            }
        }
    }
}
