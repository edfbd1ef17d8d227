use super::super::{Response, SensorError, SensorModel};

#[test]
fn true_calibration_matches_the_parameters() {
    let model = SensorModel { gain_db: 20.0, ..SensorModel::reference() }; // ×10
    let pt = model.photon_transfer();
    assert!((pt.electrons_per_count - 0.24).abs() < 1e-12);
    assert_eq!(pt.read_noise_electrons, 5.0);
    assert_eq!(pt.full_well_electrons, 10_000.0);
    assert!(pt.validate().is_ok());
    // 20 e/s × 0.5 s = 10 e, over 0.24 e per count.
    assert!((model.dark_counts(0.5) - 10.0 / 0.24).abs() < 1e-9);
    let dark = model.dark_model();
    assert!(dark.validate().is_ok());
    assert!((dark.dark_counts_at(0.5) - model.dark_counts(0.5)).abs() < 1e-9);
}

#[test]
fn validation_names_the_bad_field() {
    let cases: Vec<(SensorModel, &str)> = vec![
        (SensorModel { quantum_efficiency: 1.5, ..SensorModel::reference() }, "quantum_efficiency"),
        (SensorModel { electrons_per_count: 0.0, ..SensorModel::reference() }, "electrons_per_count"),
        (SensorModel { read_noise_electrons: f64::NAN, ..SensorModel::reference() }, "read_noise_electrons"),
        (SensorModel { bit_depth: 17, ..SensorModel::reference() }, "bit_depth"),
        (SensorModel { bit_depth: 0, ..SensorModel::reference() }, "bit_depth"),
        (SensorModel { pedestal_counts: 4095.0, ..SensorModel::reference() }, "pedestal_counts"),
        (SensorModel { gain_db: f64::INFINITY, ..SensorModel::reference() }, "gain_db"),
        (SensorModel { response: Response::Gamma(0.0), ..SensorModel::reference() }, "response"),
    ];
    for (model, want) in cases {
        match model.validate() {
            Err(SensorError::Parameter { field, .. }) => assert_eq!(field, want),
            other => panic!("{want}: expected a parameter error, got {other:?}"),
        }
    }
    assert!(SensorModel::reference().validate().is_ok());
}

#[test]
fn saturation_count_follows_bit_depth() {
    assert_eq!(SensorModel::reference().saturation_counts(), 4095);
    assert_eq!(SensorModel { bit_depth: 16, ..SensorModel::reference() }.saturation_counts(), 65535);
    assert_eq!(SensorModel { bit_depth: 8, pedestal_counts: 4.0, ..SensorModel::reference() }.saturation_counts(), 255);
}

/// The stated σ (photon + dark + read) is the spread `expose` draws: 10⁵ photosites at
/// 2 000 e, the quantisation's K²/12 taken out (the variance's own error is ≈ 0.5 %).
#[test]
fn noise_sigma_is_the_spread_of_exposed_photosites() {
    use super::{flat, photons_for, variance};
    let model = SensorModel::reference();
    let t = 0.01;
    let raw = model.expose(&flat(400, 250, photons_for(&model, 2000.0, t)), t, 11, 2).unwrap();
    let k = model.effective_electrons_per_count();
    let measured = (variance(&raw) * k * k - k * k / 12.0).sqrt();
    let stated = model.noise_sigma_electrons(2000.0, t);
    assert!((stated - (2000.0f64 + 20.0 * t + 25.0).sqrt()).abs() < 1e-12);
    assert!((measured / stated - 1.0).abs() < 0.01, "measured {measured} e, stated {stated} e");
}
