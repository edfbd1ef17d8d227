use crate::{fit_camera_flat_field, CalibrateError, FlatFrames};

/// Frames of a 40 × 30 sensor: a known flat times `level` above a dark of 100 counts,
/// with a deterministic ±`noise` count pattern that differs per frame.
fn frames(level: f64, noise: f64, count: usize, flat: impl Fn(usize) -> f64) -> Vec<Vec<u16>> {
    (0..count)
        .map(|k| {
            (0..1200)
                .map(|i| {
                    let wobble = (((i * 7919 + k * 104_729) % 1000) as f64 / 999.0 - 0.5) * 2.0 * noise;
                    (100.0 + level * flat(i) + wobble).round() as u16
                })
                .collect()
        })
        .collect()
}

fn refs(v: &[Vec<u16>]) -> Vec<&[u16]> {
    v.iter().map(|f| f.as_slice()).collect()
}

#[test]
fn a_flat_field_comes_back_normalised_to_a_mean_of_one() {
    let flat = |i: usize| {
        let (x, y) = ((i % 40) as f64 - 19.5, (i / 40) as f64 - 14.5);
        1.0 - 0.2 * (x * x + y * y) / (19.5f64.powi(2) + 14.5f64.powi(2))
    };
    let lit = frames(2000.0, 0.0, 4, flat);
    let capped = frames(0.0, 0.0, 2, |_| 0.0);
    let fit = fit_camera_flat_field(&FlatFrames { width_px: 40, height_px: 30, lit: &refs(&lit), capped: &refs(&capped), saturation_counts: 4095 }).unwrap();
    let gain = &fit.flat_field.map.image.channels[0].1;
    let mean_true = (0..1200).map(flat).sum::<f64>() / 1200.0;
    for i in [0, 20 * 40 + 10, 1199] {
        assert!((gain[i] as f64 - flat(i) / mean_true).abs() < 1e-3, "pixel {i}: {} against {}", gain[i], flat(i) / mean_true);
    }
    assert!((gain.iter().map(|g| *g as f64).sum::<f64>() / 1200.0 - 1.0).abs() < 1e-6);
    assert!(fit.noise_rel_rms < 1e-3, "noise-free frames: {}", fit.noise_rel_rms);

    // Noise shows in the fit's own estimate of it.
    let noisy = frames(2000.0, 40.0, 4, flat);
    let fit = fit_camera_flat_field(&FlatFrames { width_px: 40, height_px: 30, lit: &refs(&noisy), capped: &refs(&capped), saturation_counts: 4095 }).unwrap();
    assert!(fit.noise_rel_rms > 1e-3 && fit.noise_rel_rms < 2e-2, "{}", fit.noise_rel_rms);
}

#[test]
fn saturated_dark_or_mismatched_frames_are_refused() {
    let capped = frames(0.0, 0.0, 1, |_| 0.0);
    let bright = frames(4000.0, 0.0, 2, |_| 1.0);
    let err = fit_camera_flat_field(&FlatFrames { width_px: 40, height_px: 30, lit: &refs(&bright), capped: &refs(&capped), saturation_counts: 4095 }).unwrap_err();
    assert!(err.to_string().contains("saturates at pixel (0, 0)"), "{err}");
    let dim = frames(0.0, 0.0, 2, |_| 1.0);
    assert!(matches!(fit_camera_flat_field(&FlatFrames { width_px: 40, height_px: 30, lit: &refs(&dim), capped: &refs(&capped), saturation_counts: 4095 }), Err(CalibrateError::Unphysical { .. })));
    let one = frames(100.0, 0.0, 1, |_| 1.0);
    assert!(matches!(fit_camera_flat_field(&FlatFrames { width_px: 40, height_px: 30, lit: &refs(&one), capped: &refs(&capped), saturation_counts: 4095 }), Err(CalibrateError::TooFewSamples { .. })));
    let lit = frames(100.0, 0.0, 2, |_| 1.0);
    let err = fit_camera_flat_field(&FlatFrames { width_px: 40, height_px: 31, lit: &refs(&lit), capped: &refs(&capped), saturation_counts: 4095 }).unwrap_err();
    assert!(err.to_string().contains("needs 1240"), "{err}");
}
