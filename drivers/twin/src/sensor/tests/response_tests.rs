use super::super::{Response, SensorError, SensorModel};
use super::{flat, mean, photons_for};

#[test]
fn gamma_calibration_table_inverts_the_curve() {
    let model = SensorModel { response: Response::Gamma(2.2), read_noise_electrons: 0.0, ..SensorModel::reference() };
    let table = model.camera_response().unwrap();
    assert!(table.validate().is_ok());
    let s = model.full_scale_counts();
    for linear in [5.0, 100.0, 1000.0, 3000.0] {
        let z = s * (linear / s).powf(1.0 / 2.2);
        let back = table.inverse(z);
        assert!((back - linear).abs() / linear < 2e-3, "{linear} → {z} → {back}");
    }
}

#[test]
fn gamma_brightens_a_mid_grey_as_predicted() {
    let model = SensorModel { response: Response::Gamma(2.2), ..SensorModel::reference() };
    let electrons = 2000.0;
    let raw = model.expose(&flat(128, 128, photons_for(&model, electrons, 0.01)), 0.01, 4, 2).unwrap();
    let predicted = model.predicted_mean_counts(electrons + model.dark_current_electrons_per_sec * 0.01).unwrap();
    let linear = SensorModel::reference().predicted_mean_counts(electrons).unwrap();
    assert!(predicted > linear + 500.0, "gamma lifts mid-grey: {predicted} vs {linear}");
    assert!((mean(&raw) - predicted).abs() < 1.0, "{} vs {predicted}", mean(&raw));
}

#[test]
fn table_response_is_applied_and_a_bad_table_refused() {
    let table = Response::Table { linear_counts: vec![0.0, 1000.0, 5000.0], response_counts: vec![0.0, 2000.0, 4000.0] };
    let model = SensorModel { response: table, ..SensorModel::reference() };
    // 1200 e / 2.4 = 500 linear counts → 1000 response counts, + 64.
    let predicted = model.predicted_mean_counts(1200.0).unwrap();
    assert!((predicted - 1064.0).abs() < 1e-9);
    let bad = Response::Table { linear_counts: vec![0.0, 0.0], response_counts: vec![0.0, 1.0] };
    assert!(matches!(bad.validate(), Err(SensorError::Response(_))));
}
