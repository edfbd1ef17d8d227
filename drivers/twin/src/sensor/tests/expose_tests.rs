use super::super::{Image, SensorError, SensorModel, ROWS_PER_BLOCK};
use super::{flat, mean, photons_for, variance};

#[test]
fn bright_pixel_reads_saturation_and_is_flagged() {
    let model = SensorModel::reference();
    let mut light = vec![photons_for(&model, 100.0, 0.01); 64];
    light[10] = 1e12; // far past the full well
    let raw = model.expose(&Image::new(8, 8, light).unwrap(), 0.01, 7, 1).unwrap();
    assert_eq!(raw.samples[10], 4095);
    assert_eq!(raw.samples[10], model.saturation_counts());
    assert!(raw.saturated[10]);
    assert_eq!(raw.saturated_count(), 1, "only the bright photosite saturates");
}

#[test]
fn full_well_below_adc_top_is_flagged_at_its_own_level() {
    // K = 4: the full well (10 000 e) reads 2500 + 64 counts, well under 4095, so the
    // counts alone do not show it; the twin's flag does.
    let model = SensorModel { electrons_per_count: 4.0, ..SensorModel::reference() };
    let raw = model.expose(&flat(4, 4, 1e12), 0.01, 1, 1).unwrap();
    assert!(raw.samples.iter().all(|s| *s == 2564), "{:?}", raw.samples);
    assert!(raw.saturated.iter().all(|s| *s));
}

#[test]
fn dark_frame_mean_is_pedestal_plus_dark_without_clipping() {
    let model = SensorModel::reference();
    let exposure_secs = 0.1;
    let raw = model.expose(&flat(256, 256, 0.0), exposure_secs, 11, 2).unwrap();
    let predicted = model.pedestal_counts + model.dark_counts(exposure_secs);
    let standard_error = (variance(&raw) / raw.samples.len() as f64).sqrt();
    assert!((mean(&raw) - predicted).abs() < 4.0 * standard_error, "mean {} vs {predicted} ± {standard_error}", mean(&raw));
    assert!(raw.samples.iter().all(|s| *s > 0), "the pedestal keeps every dark pixel above zero");
    assert_eq!(raw.saturated_count(), 0);
}

#[test]
fn without_a_pedestal_the_dark_mean_is_biased() {
    // The same dark frame with no pedestal clips read noise at zero counts, so the
    // previous test's check would fail: it is what the pedestal is for.
    let model = SensorModel { pedestal_counts: 0.0, ..SensorModel::reference() };
    let raw = model.expose(&flat(256, 256, 0.0), 0.1, 11, 2).unwrap();
    let standard_error = (variance(&raw) / raw.samples.len() as f64).sqrt();
    assert!(mean(&raw) - model.dark_counts(0.1) > 10.0 * standard_error);
}

#[test]
fn same_seed_same_frame_other_seed_other_frame() {
    let model = SensorModel::reference();
    let light = flat(40, 40, photons_for(&model, 2000.0, 0.01));
    let a = model.expose(&light, 0.01, 42, 1).unwrap();
    let b = model.expose(&light, 0.01, 42, 1).unwrap();
    let c = model.expose(&light, 0.01, 43, 1).unwrap();
    assert_eq!(a, b);
    let differing = a.samples.iter().zip(&c.samples).filter(|(x, y)| x != y).count();
    assert!(differing > a.samples.len() / 2, "only {differing} photosites differ");
}

#[test]
fn thread_count_does_not_change_a_single_sample() {
    let model = SensorModel::reference();
    // 7.x blocks of rows: the threads get uneven shares, and the last block is short.
    let height = 7 * ROWS_PER_BLOCK + 5;
    let light = flat(33, height, photons_for(&model, 500.0, 0.01));
    let one = model.expose(&light, 0.01, 9, 1).unwrap();
    for threads in [2, 3, 64] {
        assert_eq!(one, model.expose(&light, 0.01, 9, threads).unwrap(), "{threads} threads");
    }
    assert_eq!(one, model.expose(&light, 0.01, 9, 0).unwrap(), "0 threads counts as 1");
}

#[test]
fn rows_in_different_blocks_draw_differently() {
    // A flat field must not repeat its noise from block to block (a stream per block).
    let model = SensorModel::reference();
    let light = flat(64, 2 * ROWS_PER_BLOCK, photons_for(&model, 2000.0, 0.01));
    let raw = model.expose(&light, 0.01, 5, 1).unwrap();
    let block = (ROWS_PER_BLOCK * 64) as usize;
    assert_ne!(raw.samples[..block], raw.samples[block..]);
}

#[test]
fn six_db_of_gain_doubles_the_signal_in_counts() {
    let base = SensorModel::reference();
    let gained = SensorModel { gain_db: 20.0 * 2f64.log10(), ..SensorModel::reference() };
    let light = flat(128, 128, photons_for(&base, 1000.0, 0.01));
    let above = |m: &SensorModel| mean(&m.expose(&light, 0.01, 3, 2).unwrap()) - m.pedestal_counts;
    let ratio = above(&gained) / above(&base);
    assert!((ratio - 2.0).abs() < 0.01, "ratio {ratio}");
    assert!((gained.photon_transfer().electrons_per_count - base.electrons_per_count / 2.0).abs() < 1e-12);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let model = SensorModel::reference();
    let light = flat(4, 4, 1.0);
    assert!(matches!(model.expose(&light, -1.0, 0, 1), Err(SensorError::Exposure(_))));
    assert!(matches!(model.expose(&light, f64::NAN, 0, 1), Err(SensorError::Exposure(_))));
    let mut px = vec![1.0; 16];
    px[5] = f64::NAN;
    let bad = Image::new(4, 4, px).unwrap();
    assert!(matches!(model.expose(&bad, 0.01, 0, 1), Err(SensorError::Irradiance { index: 5, .. })));
    let broken = SensorModel { full_well_electrons: -1.0, ..SensorModel::reference() };
    assert!(matches!(broken.expose(&light, 0.01, 0, 1), Err(SensorError::Parameter { field: "full_well_electrons", .. })));
}

#[test]
fn zero_exposure_reads_the_pedestal_plus_read_noise() {
    let model = SensorModel::reference();
    let raw = model.expose(&flat(128, 128, 1e6), 0.0, 2, 1).unwrap();
    let k = model.effective_electrons_per_count();
    let predicted_variance = (model.read_noise_electrons / k).powi(2) + 1.0 / 12.0;
    assert!((mean(&raw) - model.pedestal_counts).abs() < 0.1);
    assert!((variance(&raw) / predicted_variance - 1.0).abs() < 0.05, "variance {}", variance(&raw));
}
