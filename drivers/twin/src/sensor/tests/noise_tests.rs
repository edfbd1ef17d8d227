use super::super::{noise_variance_check, noise_variance_check_with, Response, SensorError, SensorModel, NOISE_CHECK_FRACTIONS_OF_FULL_WELL};

#[test]
fn noise_figure_is_within_three_percent_at_1e5_samples() {
    let check = noise_variance_check(100_000, 2024);
    assert_eq!(check.failure, None);
    assert_eq!(check.levels.len(), NOISE_CHECK_FRACTIONS_OF_FULL_WELL.len());
    for level in &check.levels {
        assert!(level.samples >= 100_000);
        assert!(level.rel_error_mean.is_finite() && level.rel_error_variance.is_finite());
    }
    // The levels span read-noise dominated to near the full well.
    assert!(check.levels[0].mean_electrons < 200.0 && check.levels[4].mean_electrons > 7000.0);
    assert!(check.max_rel_error < 0.03, "{check:#?}");
}

#[test]
fn a_wrong_read_noise_fails_the_check() {
    let truth = SensorModel::reference();
    let wrong = SensorModel { read_noise_electrons: 2.0 * truth.read_noise_electrons, ..SensorModel::reference() };
    let check = noise_variance_check_with(&truth, &wrong, 100_000, 2024, 2).unwrap();
    assert!(check.max_rel_error > 0.03, "{check:#?}");
    // It is the variance that fails, at the dark end where read noise matters.
    assert!(check.levels[0].rel_error_variance > 0.1);
    assert!(check.levels.iter().all(|l| l.rel_error_mean < 0.01));
}

#[test]
fn a_wrong_conversion_gain_fails_the_check() {
    let truth = SensorModel::reference();
    let wrong = SensorModel { electrons_per_count: 1.05 * truth.electrons_per_count, ..SensorModel::reference() };
    let check = noise_variance_check_with(&truth, &wrong, 20_000, 1, 2).unwrap();
    assert!(check.max_rel_error > 0.03, "{check:#?}");
}

#[test]
fn a_setup_that_would_clip_or_bend_is_refused() {
    // Full well so close to the ADC top that 80 % of it saturates the counts.
    let clipping = SensorModel { electrons_per_count: 1.0, ..SensorModel::reference() };
    assert!(matches!(noise_variance_check_with(&clipping, &clipping, 100, 1, 1), Err(SensorError::NoiseCheckSetup { .. })));
    let curved = SensorModel { response: Response::Gamma(2.2), ..SensorModel::reference() };
    assert!(matches!(noise_variance_check_with(&curved, &curved, 100, 1, 1), Err(SensorError::NoiseCheckSetup { .. })));
}

#[test]
#[ignore = "prints the noise figure's table; run with --ignored --nocapture"]
fn print_noise_figure() {
    let check = noise_variance_check(100_000, 2024);
    for l in &check.levels {
        println!("{:8.1} e  mean {:9.3}/{:9.3}  var {:9.3}/{:9.3}  rel {:.5} {:.5}", l.mean_electrons, l.measured_mean_counts, l.predicted_mean_counts, l.measured_variance_counts2, l.predicted_variance_counts2, l.rel_error_mean, l.rel_error_variance);
    }
    println!("max {:.5}", check.max_rel_error);
    assert!(check.max_rel_error.is_finite());
}
