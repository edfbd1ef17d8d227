//! `photon_transfer` and `pair_stats`: exact analytic input, refusals, and the twin's
//! reference sensor.

use crate::{pair_stats, photon_transfer, CalibrateError, PairStats, PhotonTransferConfig, MIN_LINEAR_LEVELS};
use vilcap_twin::sensor::{Image, SensorModel};

const K: f64 = 2.4;
const READ_E: f64 = 5.0;
const DARK_MEAN: f64 = 64.5;

/// The noise-free photon-transfer curve: mean and variance as the model states them.
fn analytic(signal_counts: f64) -> PairStats {
    PairStats {
        mean_counts: DARK_MEAN + signal_counts,
        temporal_variance_counts2: READ_E * READ_E / (K * K) + 1.0 / 12.0 + signal_counts / K,
        samples: 1_000_000,
        clipped_fraction: 0.0,
    }
}

#[test]
fn analytic_curve_gives_k_and_read_noise_exactly() {
    let config = PhotonTransferConfig::for_bit_depth(12);
    let mut levels: Vec<PairStats> = [20.0, 50.0, 100.0, 300.0, 800.0, 1500.0, 2500.0, 3500.0].map(analytic).to_vec();
    // Near saturation the variance collapses: that level must be left out.
    levels.push(PairStats { temporal_variance_counts2: 3.0, ..analytic(4000.0) });
    levels.push(PairStats { clipped_fraction: 0.01, ..analytic(3600.0) });
    let fit = photon_transfer(&analytic(0.0), &levels, &config).unwrap();
    let p = &fit.photon_transfer;
    assert!((p.electrons_per_count / K - 1.0).abs() < 1e-12, "{p:?}");
    assert!((p.read_noise_electrons / READ_E - 1.0).abs() < 1e-12, "{p:?}");
    assert!((p.full_well_electrons - K * (4095.0 - DARK_MEAN)).abs() < 1e-6);
    assert_eq!(fit.levels_excluded, vec![8, 9]);
    assert_eq!(fit.levels_used, (0..8).collect::<Vec<_>>());
    assert!(fit.max_rel_residual < 1e-12);
}

#[test]
fn refusals() {
    let config = PhotonTransferConfig::for_bit_depth(12);
    let few = [analytic(100.0), analytic(200.0)];
    assert_eq!(photon_transfer(&analytic(0.0), &few, &config), Err(CalibrateError::TooFewLevels { found: 2, need: MIN_LINEAR_LEVELS }));
    let levels = [100.0, 500.0, 1000.0].map(analytic);
    let quiet = PairStats { temporal_variance_counts2: 0.1, ..analytic(0.0) };
    assert!(matches!(photon_transfer(&quiet, &levels, &config), Err(CalibrateError::InvalidInput { input, .. }) if input == "dark"));
    let nan = [analytic(100.0), PairStats { mean_counts: f64::NAN, ..analytic(1.0) }, analytic(900.0)];
    assert!(matches!(photon_transfer(&analytic(0.0), &nan, &config), Err(CalibrateError::InvalidInput { input, .. }) if input == "levels[1]"));
    let flat = [100.0, 500.0, 1000.0].map(|s| PairStats { temporal_variance_counts2: 4.0, ..analytic(s) });
    assert!(matches!(photon_transfer(&analytic(0.0), &flat, &config), Err(CalibrateError::Unphysical { quantity: "slope", .. })));
    let bad = PhotonTransferConfig { saturation_margin: 1.5, ..config.clone() };
    assert!(matches!(photon_transfer(&analytic(0.0), &levels, &bad), Err(CalibrateError::InvalidInput { input, .. }) if input == "saturation_margin"));
    assert!(matches!(pair_stats(&[1, 2], &[1], 4095), Err(CalibrateError::InvalidInput { input, .. }) if input == "second"));
    assert!(pair_stats(&[1], &[1], 4095).is_err());
}

#[test]
fn pair_stats_cancel_the_fixed_pattern() {
    let s = pair_stats(&[10, 12, 14, 16], &[10, 10, 10, 10], 15).unwrap();
    assert_eq!(s.mean_counts, 11.5);
    assert!((s.temporal_variance_counts2 - 10.0 / 3.0).abs() < 1e-12);
    assert_eq!(s.samples, 4);
    assert_eq!(s.clipped_fraction, 1.0 / 8.0);
    // A pattern common to both frames does not count.
    let pattern = [100u16, 900, 300, 2000];
    assert_eq!(pair_stats(&pattern, &pattern, 4095).unwrap().temporal_variance_counts2, 0.0);
}

/// The reference sensor's flat fields: K and σ_read within a few per cent.
#[test]
fn twin_sensor_gives_its_k_and_read_noise() {
    let sensor = SensorModel::reference();
    let dt = 1e-3;
    let pair = |electrons: f64, seed: u64| {
        let photons_per_sec = electrons / (sensor.quantum_efficiency * dt);
        let flat = Image::filled(256, 256, photons_per_sec).unwrap();
        let a = sensor.expose(&flat, dt, seed, 2).unwrap();
        let b = sensor.expose(&flat, dt, seed + 1, 2).unwrap();
        pair_stats(&a.samples, &b.samples, sensor.saturation_counts()).unwrap()
    };
    let dark = pair(0.0, 1);
    let levels: Vec<PairStats> = [100.0, 500.0, 2000.0, 5000.0, 8000.0, 9900.0].iter().enumerate().map(|(i, e)| pair(*e, 10 + 2 * i as u64)).collect();
    let fit = photon_transfer(&dark, &levels, &PhotonTransferConfig::for_bit_depth(sensor.bit_depth)).unwrap();
    let p = &fit.photon_transfer;
    assert!((p.electrons_per_count / sensor.effective_electrons_per_count() - 1.0).abs() < 0.03, "{p:?}");
    assert!((p.read_noise_electrons / sensor.read_noise_electrons - 1.0).abs() < 0.05, "{p:?}");
    assert_eq!(fit.levels_excluded, vec![5], "9900 e is past the ADC's top");
}
