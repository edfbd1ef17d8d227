//! Projector colour from synthetic patches of a known `g`, `M` and black, with and
//! without noise; and the inverse `g⁻¹ M⁻¹` on the test vectors of the compositor's own
//! tests (vilcap-illumination `compose/tests.rs`: the black-offset case and the GPU
//! comparison's mixing), so a fitted calibration is shown to give back what the
//! compositor asks for.

use crate::colour::response::monotone_fit;
use crate::{drives_for_camera_light, fit_camera_from_probe, fit_projector_colour, primaries_from_camera, CalibrateError, ColourSweep, PatchMeasurement};
use vilcap_scene::calibration::{Channel, FlatField, Mixing, ProjectorResponse, DRIVE_LEVELS, MIXING_FORMAT_VERSION};

const CHANNELS: [Channel; 3] = [Channel::Red, Channel::Green, Channel::Blue];

/// The world's response with a knee (src/scene/src/world/projector.rs).
fn knee_response(v: f64, gamma: f64, knee: f64) -> f64 {
    if v >= knee { v.powf(gamma) } else { knee.powf(gamma) * (v / knee).powf(2.0 * gamma) }
}

/// `gamma_with_knee_response` of vilcap-illumination (linear below the knee), the
/// compositor tests' response.
fn linear_knee_table(gamma: f64, knee: f64) -> Vec<f64> {
    (0..DRIVE_LEVELS)
        .map(|k| {
            let v = k as f64 / 255.0;
            if v < knee { knee.powf(gamma) * v / knee } else { v.powf(gamma) }
        })
        .collect()
}

fn table_of(f: impl Fn(f64) -> f64) -> Vec<f64> {
    (0..DRIVE_LEVELS).map(|k| f(k as f64 / 255.0)).collect()
}

struct Truth {
    response: ProjectorResponse,
    mixing: [[f64; 3]; 3],
    /// Black light added to every patch (counts/s), beyond `M g(0)`.
    black: [f64; 3],
}

impl Truth {
    /// Per primary its own gamma and knee, a DLP-like mixing at ~1000 counts/s, black 1e-3.
    fn rig() -> Truth {
        let response = ProjectorResponse {
            format_version: 1,
            red_rel: table_of(|v| knee_response(v, 2.1, 0.03)),
            green_rel: table_of(|v| knee_response(v, 2.2, 0.04)),
            blue_rel: table_of(|v| knee_response(v, 2.4, 0.03)),
        };
        let mixing = [[900.0, 100.0, 20.0], [80.0, 850.0, 70.0], [20.0, 120.0, 880.0]];
        let black = [0, 1, 2].map(|r| 1e-3 * mixing[r].iter().sum::<f64>());
        Truth { response, mixing, black }
    }

    /// Camera light of a drive (the projector's table is linear between entries).
    fn light(&self, drive: [f64; 3]) -> [f64; 3] {
        let g = [0, 1, 2].map(|c| self.response.forward(CHANNELS[c], drive[c]));
        [0, 1, 2].map(|r| self.black[r] + (0..3).map(|c| self.mixing[r][c] * g[c]).sum::<f64>())
    }
}

/// A deterministic normal deviate stream (splitmix64 + Box–Muller).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// A patch measured with relative noise `sigma_rel · √(mean / full)` (shot-noise-like,
/// `full` the brightest light) plus a floor of `sigma_rel · 1e-3 · full`.
fn measure(truth: &Truth, drive: [f64; 3], sigma_rel: f64, noise: &mut Noise) -> PatchMeasurement {
    let mean = truth.light(drive);
    let full = truth.light([1.0; 3]).iter().copied().fold(0.0, f64::max);
    let sd = mean.map(|m| sigma_rel * ((m.max(0.0) * full).sqrt() + 1e-3 * full));
    let counts_per_sec_rgb = [0, 1, 2].map(|r| mean[r] + sd[r] * noise.normal());
    PatchMeasurement { drive_rgb: drive, counts_per_sec_rgb, variance_rgb: sd.map(|s| s * s) }
}

fn sweep(truth: &Truth, sigma_rel: f64, seed: u64) -> ColourSweep {
    let mut noise = Noise(seed);
    // The black averaged over more frames: a tenth of the noise.
    let black = measure(truth, [0.0; 3], sigma_rel / 10.0, &mut noise);
    let ramps = [0, 1, 2].map(|c| {
        (0..DRIVE_LEVELS)
            .map(|k| {
                let mut d = [0.0; 3];
                d[c] = k as f64 / 255.0;
                measure(truth, d, sigma_rel, &mut noise)
            })
            .collect()
    });
    let mut mixes = Vec::new();
    for level in [1.0, 0.75, 0.5] {
        for bits in 1..8u32 {
            let d = [0, 1, 2].map(|c| if bits & (1 << c) != 0 { level } else { 0.0 });
            mixes.push(measure(truth, d, sigma_rel, &mut noise));
        }
    }
    ColourSweep { black, ramps, mixes }
}

/// Largest relative error of the fitted table against the true one (both relative to
/// their full drive) over drives whose true level is in [floor, 1].
fn level_error(fit: &ProjectorResponse, truth: &ProjectorResponse, floor: f64) -> f64 {
    let mut worst = 0.0f64;
    for ch in CHANNELS {
        let (t, f) = (truth.table(ch), fit.table(ch));
        let (t0, t1) = (t[0], t[DRIVE_LEVELS - 1]);
        for k in 0..DRIVE_LEVELS {
            let want = (t[k] - t0) / (t1 - t0);
            if want >= floor {
                worst = worst.max((f[k] / want - 1.0).abs());
            }
        }
    }
    worst
}

/// Both matrices scaled so that `M · 1` has unit green; the largest entry difference.
fn normalised_mixing_error(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let (sa, sb) = (a[1].iter().sum::<f64>(), b[1].iter().sum::<f64>());
    (0..9).map(|i| (a[i / 3][i % 3] / sa - b[i / 3][i % 3] / sb).abs()).fold(0.0, f64::max)
}

#[test]
fn noise_free_patches_give_back_the_tables_the_mixing_and_the_black() {
    let truth = Truth::rig();
    let fit = fit_projector_colour(&sweep(&truth, 0.0, 1)).unwrap();
    // Exact but for the smoothing's bend where the knee's kink is (levels ~1e-4).
    for ch in CHANNELS {
        for (k, (f, t)) in fit.response.table(ch).iter().zip(truth.response.table(ch)).enumerate() {
            let tol = if *t >= 0.01 { 2e-5 * t } else { 5e-5 };
            assert!((f - t).abs() < tol, "{ch:?} k = {k}: {f} vs {t}");
        }
    }
    for r in 0..3 {
        for c in 0..3 {
            assert!((fit.mixing.camera_from_projector[r][c] / truth.mixing[r][c] - 1.0).abs() < 1e-5, "M[{r}][{c}]");
        }
        assert!((fit.black_counts_per_sec_rgb[r] - truth.black[r]).abs() < 1e-12);
    }
    assert!(fit.residuals.mixing_max_rel < 1e-6 && fit.residuals.response_rms_rel < 1e-7, "{:?}", fit.residuals);
    // The knee is in the table: at drive 3/255 the light is far below the power law's.
    let g = fit.response.table(Channel::Red);
    assert!(g[3] < 0.2 * (3.0f64 / 255.0).powf(2.1), "{}", g[3]);
    assert!(fit.black_level_uniform().validate().is_ok());
}

#[test]
fn noisy_patches_give_levels_within_a_percent_and_beat_the_seed_quadratic() {
    let truth = Truth::rig();
    // 0.05 % noise at full light per patch (a patch of ~10³ pixels averaged), 0.16 % at
    // a level of 0.1, more on dimmer ones.
    let fit = fit_projector_colour(&sweep(&truth, 5e-4, 7)).unwrap();
    fit.response.validate().unwrap();
    let err = level_error(&fit.response, &truth.response, 0.1);
    assert!(err < 0.01, "table: {err}");
    assert!(normalised_mixing_error(&fit.mixing.camera_from_projector, &truth.mixing) < 0.01);
    let black_fs = (0..3).map(|r| (fit.black_counts_per_sec_rgb[r] - truth.black[r]).abs()).fold(0.0, f64::max) / truth.mixing[1].iter().sum::<f64>();
    assert!(black_fs < 1e-3, "{black_fs}");
    // The monotone fit pooled some noisy neighbours and the residual is the noise's size.
    assert!(fit.residuals.pooled_samples > 0);
    assert!(fit.residuals.response_rms_rel > 1e-4 && fit.residuals.response_rms_rel < 0.02, "{:?}", fit.residuals);
    // The seed's quadratic cannot follow x^2.2 and its knee.
    let mut quad = 0.0f64;
    for (c, ch) in CHANNELS.into_iter().enumerate() {
        for (k, t) in truth.response.table(ch).iter().enumerate() {
            if *t >= 0.1 {
                quad = quad.max((fit.quadratic.level(c, k as f64 / 255.0) / t - 1.0).abs());
            }
        }
    }
    assert!(quad > 3.0 * err && quad > 0.01, "quadratic {quad} vs table {err}");
}

#[test]
fn requests_inverted_through_a_fitted_calibration_come_back_through_the_true_projector() {
    // The compositor test `a_response_with_a_black_offset_and_a_scale_is_inverted_relative_to_black`:
    // g(0) = 0.05, g(1) = 2, its M, S_l = 2 and the probe value (0.7, 1.3, 0.4): the
    // screen must show G M (g(k) − g(0)) = S · value above black.
    let table: Vec<f64> = linear_knee_table(2.2, 0.06).iter().map(|v| 0.05 + 1.95 * v).collect();
    let response = ProjectorResponse { format_version: 1, red_rel: table.clone(), green_rel: table.clone(), blue_rel: table };
    let mixing = [[3.0, 0.4, 0.1], [0.5, 2.5, 0.3], [0.1, 0.2, 2.0]];
    let truth = Truth { response: response.clone(), mixing, black: [0.01, 0.012, 0.009] };
    let true_mixing = Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: mixing };
    let above_black = |drive: [f64; 3]| {
        let l = truth.light(drive);
        let b = truth.light([0.0; 3]);
        [0, 1, 2].map(|r| l[r] - b[r])
    };
    let request = [0.7, 1.3, 0.4].map(|v| 2.0 * v);
    // With the true calibration the inverse is exact (the compositor's formula).
    let exact = drives_for_camera_light(&true_mixing, &response, request).unwrap();
    let shown = above_black(exact.drive_rgb);
    for r in 0..3 {
        assert!((shown[r] - request[r]).abs() < 1e-9 * request[r], "channel {r}: {} vs {}", shown[r], request[r]);
    }
    assert_eq!(exact.clipped, [false; 3]);
    // The fit folds g(0) into the black and the span into M: the primaries it asks for
    // differ, the light does not.
    let fit = fit_projector_colour(&sweep(&truth, 0.0, 3)).unwrap();
    assert!((fit.mixing.camera_from_projector[0][0] / (3.0 * 1.95) - 1.0).abs() < 1e-5, "{:?}", fit.mixing);
    let q_fit = primaries_from_camera(&fit.mixing, &fit.response, request).unwrap();
    let q_true = primaries_from_camera(&true_mixing, &response, request).unwrap();
    for c in 0..3 {
        assert!((q_fit[c] / q_true[c] - 1.0).abs() < 1e-5, "q[{c}]: {} vs {}", q_fit[c], q_true[c]);
    }
    // From noisy patches: requests over the range come back within half a percent.
    let fit = fit_projector_colour(&sweep(&truth, 5e-4, 11)).unwrap();
    let mut noise = Noise(99);
    let mut worst = 0.0f64;
    for _ in 0..500 {
        // Level values 0.1–1 of each primary, as camera light (in gamut by construction).
        let q: [f64; 3] = std::array::from_fn(|_| 0.1 + 0.9 * noise.uniform());
        let g = |c: usize| truth.response.forward(CHANNELS[c], 0.0) + q[c] * 1.95;
        let want = above_black([0, 1, 2].map(|c| truth.response.inverse(CHANNELS[c], g(c)).drive));
        let got = above_black(drives_for_camera_light(&fit.mixing, &fit.response, want).unwrap().drive_rgb);
        for r in 0..3 {
            worst = worst.max((got[r] / want[r] - 1.0).abs());
        }
    }
    assert!(worst < 0.005, "{worst}");
}

#[test]
fn the_gpu_comparison_vectors_invert_through_a_fitted_calibration() {
    // drivers/projector's GPU-vs-CPU compose test: this M, gamma_with_knee(2.2, 0.06).
    let t = linear_knee_table(2.2, 0.06);
    let response = ProjectorResponse { format_version: 1, red_rel: t.clone(), green_rel: t.clone(), blue_rel: t };
    let mixing = [[900.0, 120.0, 30.0], [200.0, 1100.0, 90.0], [20.0, 150.0, 800.0]];
    let truth = Truth { response, mixing, black: [1.0, 1.2, 0.9] };
    let fit = fit_projector_colour(&sweep(&truth, 5e-4, 5)).unwrap();
    assert!(level_error(&fit.response, &truth.response, 0.1) < 0.005);
    // S_l = 300 counts/s per level value (the test's first region), probe values at
    // the sky's scale.
    for value in [[0.4, 0.5, 0.3], [0.3, 0.25, 1.0], [0.9, 0.4, 0.6]] {
        let want = value.map(|v| 300.0 * v);
        let d = drives_for_camera_light(&fit.mixing, &fit.response, want).unwrap();
        assert_eq!(d.clipped, [false; 3], "{value:?}");
        let (l, b) = (truth.light(d.drive_rgb), truth.light([0.0; 3]));
        for r in 0..3 {
            let got = l[r] - b[r];
            assert!((got / want[r] - 1.0).abs() < 0.01, "{value:?} channel {r}: {got} vs {}", want[r]);
        }
    }
    // A request no primary mix can make is clipped and says so.
    let d = drives_for_camera_light(&fit.mixing, &fit.response, [300.0, 0.0, 0.0]).unwrap();
    assert!(d.clipped.iter().any(|c| *c), "{d:?}");
}

#[test]
fn the_monotone_fit_pools_violators_by_weight() {
    let (fit, pooled) = monotone_fit(&[1.0, 3.0, 2.0, 4.0], &[1.0, 1.0, 3.0, 1.0]);
    assert_eq!(fit, vec![1.0, 2.25, 2.25, 4.0]);
    assert_eq!(pooled, 2);
    let (fit, pooled) = monotone_fit(&[0.0, 1.0, 2.0], &[1.0; 3]);
    assert_eq!((fit, pooled), (vec![0.0, 1.0, 2.0], 0));
}

#[test]
fn the_black_map_is_the_black_times_the_screen_flat_field() {
    let fit = fit_projector_colour(&sweep(&Truth::rig(), 0.0, 1)).unwrap();
    let flat = FlatField::new(2, 1, vec![0.5, 2.0]);
    let map = fit.black_level_map(&flat).unwrap();
    map.validate().unwrap();
    let b = fit.black_counts_per_sec_rgb;
    let at = map.counts_per_sec_rgb_at(1, 0).unwrap();
    for c in 0..3 {
        assert!((at[c] - 2.0 * b[c]).abs() < 1e-4 * b[c], "{at:?} vs {b:?}");
    }
}

#[test]
fn bad_sweeps_are_refused_with_the_patch_named() {
    let truth = Truth::rig();
    let good = sweep(&truth, 0.0, 1);
    let mut short = good.clone();
    short.ramps[1].truncate(10);
    assert!(matches!(fit_projector_colour(&short), Err(CalibrateError::TooFewSamples { found: 10, .. })));
    let mut no_top = good.clone();
    no_top.ramps[2].retain(|p| p.drive_rgb[2] < 1.0);
    assert!(matches!(fit_projector_colour(&no_top), Err(CalibrateError::InvalidInput { ref input, .. }) if input == "ramps[2]"));
    let mut crossed = good.clone();
    crossed.ramps[0][5].drive_rgb[1] = 0.5;
    assert!(matches!(fit_projector_colour(&crossed), Err(CalibrateError::InvalidInput { ref input, .. }) if input == "ramps[0][5].drive_rgb"));
    let mut nan = good.clone();
    nan.mixes[2].counts_per_sec_rgb[0] = f64::NAN;
    assert!(matches!(fit_projector_colour(&nan), Err(CalibrateError::InvalidInput { ref input, .. }) if input == "mixes[2].counts_per_sec_rgb"));
    let mut over = good.clone();
    over.ramps[0][3].drive_rgb[0] = 1.5;
    assert!(fit_projector_colour(&over).is_err());
    let mut dead = good.clone();
    for p in &mut dead.ramps[1] {
        p.counts_per_sec_rgb = good.black.counts_per_sec_rgb;
    }
    assert!(matches!(fit_projector_colour(&dead), Err(CalibrateError::Unphysical { .. })));
}

#[test]
fn the_camera_from_probe_transform_is_fitted_from_reference_colours() {
    let c = [[1.05, 0.08, -0.02], [0.04, 0.97, 0.05], [-0.01, 0.06, 1.10]];
    let mut noise = Noise(4);
    let probe: Vec<[f64; 3]> = (0..24).map(|_| std::array::from_fn(|_| 0.05 + 0.9 * noise.uniform())).collect();
    let camera: Vec<[f64; 3]> = probe.iter().map(|p| [0, 1, 2].map(|r| (0..3).map(|k| c[r][k] * p[k]).sum::<f64>() * (1.0 + 1e-3 * noise.normal()))).collect();
    let fit = fit_camera_from_probe(&probe, &camera).unwrap();
    for (r, (got, want)) in fit.transform.camera_from_probe.iter().zip(&c).enumerate() {
        for k in 0..3 {
            assert!((got[k] - want[k]).abs() < 3e-3, "C[{r}][{k}] = {}", got[k]);
        }
    }
    assert!(fit.rms_rel > 1e-4 && fit.rms_rel < 3e-3, "{}", fit.rms_rel);
    // Greys only: they do not span RGB.
    let greys: Vec<[f64; 3]> = (1..6).map(|i| [0.2 * i as f64; 3]).collect();
    assert!(matches!(fit_camera_from_probe(&greys, &greys), Err(CalibrateError::Unphysical { .. })));
    assert!(matches!(fit_camera_from_probe(&probe[..2], &camera[..2]), Err(CalibrateError::TooFewSamples { .. })));
    assert!(fit_camera_from_probe(&probe, &camera[..5]).is_err());
}

#[test]
fn the_srgb_decoding_and_the_charts_layout_are_consistent() {
    use crate::{srgb8_to_linear, ColourChart};
    assert_eq!(srgb8_to_linear(0), 0.0);
    assert!((srgb8_to_linear(255) - 1.0).abs() < 1e-12);
    // 0.5 encoded is 0.214 linear; the curve is continuous at its joint (code 10 ≈ 0.0392).
    assert!((srgb8_to_linear(128) - 0.2158605).abs() < 1e-6);
    assert!((srgb8_to_linear(10) - 10.0 / 255.0 / 12.92).abs() < 1e-12);
    let chart = ColourChart::classic();
    chart.board.validate().unwrap();
    assert_eq!(chart.patch_count(), chart.reference_probe_rgb.len());
    let [w, h] = chart.board.extent_m();
    for i in 0..chart.patch_count() {
        let q = chart.patch_corners_m(i, 1.0);
        let centre = [(q[0].x + q[2].x) / 2.0, (q[0].y + q[2].y) / 2.0];
        assert_eq!(chart.patch_at_m(centre[0], centre[1]), Some(i));
        // Every patch lies on the body, clear of the tags' rows and inside the mount.
        for p in &q {
            assert!(chart.on_body_m(p.x, p.y) && p.x > 0.0 && p.x < w && p.y < h, "patch {i}: {p:?}");
        }
    }
    // The black between two patches is no patch.
    let q0 = chart.patch_corners_m(0, 1.0);
    assert_eq!(chart.patch_at_m(q0[1].x + 0.004, (q0[1].y + q0[2].y) / 2.0), None);
    // The white patch is brighter than the black one, in every channel.
    assert!((0..3).all(|c| chart.reference_probe_rgb[18][c] > 10.0 * chart.reference_probe_rgb[23][c]));
}

#[test]
fn a_chart_without_its_tags_or_with_wrong_images_is_refused() {
    use crate::{measure_chart, ChartImages, ColourChart};
    let chart = ColourChart::classic();
    let k = vilcap_apriltag::twin_board::pose_camera_intrinsics();
    let n = (k.image_width_px * k.image_height_px) as usize;
    let plane = vec![1.0; n];
    let images = ChartImages { width_px: k.image_width_px, height_px: k.image_height_px, rgb: [&plane, &plane, &plane] };
    assert!(matches!(measure_chart(&chart, &k, &[], &images), Err(CalibrateError::TooFewSamples { .. })));
    let short = vec![1.0; n - 1];
    let bad = ChartImages { rgb: [&plane, &short, &plane], ..images };
    assert!(matches!(measure_chart(&chart, &k, &[], &bad), Err(CalibrateError::InvalidInput { ref input, .. }) if input == "images.rgb[1]"));
}
