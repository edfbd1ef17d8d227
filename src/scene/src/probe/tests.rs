//! Cross-file tests of the probe module: the single hot texel, EXR files, analytic
//! integrals, bad-texel reports.

use std::f64::consts::PI;

use super::*;

/// An odd height makes the texel (h/2, h/2) of a 2h × h probe sit exactly at
/// u = 0.25, v = 0.5, which the convention says is the −y direction.
const H: usize = 33;
const W: usize = 2 * H;
const HOT: [f32; 3] = [5.0, 2.0, 0.5];

fn hot_probe(row: usize, col: usize) -> LatLongProbe {
    let mut rgb = vec![[0.0f32; 3]; W * H];
    rgb[row * W + col] = HOT;
    LatLongProbe::new(W, H, rgb).expect("shape")
}

fn close3(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= tol)
}

#[test]
fn single_hot_texel_points_where_the_convention_says() {
    let (row, col) = (H / 2, H / 2);
    let probe = hot_probe(row, col);
    assert_eq!(texel_centre_uv(row, col, W, H), (0.25, 0.5));
    let d = texel_direction(row, col, W, H);
    assert!(close3(d, [0.0, -1.0, 0.0], 1e-15), "texel at u=0.25, v=0.5 must point along -y: {d:?}");

    let (u, v) = uv_from_direction([0.0, -1.0, 0.0]).expect("direction");
    assert!((u - 0.25).abs() < 1e-15 && (v - 0.5).abs() < 1e-15, "({u}, {v})");
    let found = ((v * H as f64) as usize, (u * W as f64) as usize);
    assert_eq!(found, (row, col), "uv_from_direction must land in the hot texel");

    // Bilinear lookup at a texel centre is that texel.
    assert_eq!(probe.lookup([0.0, -1.0, 0.0]), Some(HOT.map(f64::from)));
    for dark in [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]] {
        assert_eq!(probe.lookup(dark), Some([0.0; 3]), "{dark:?} must be dark");
    }

    // Integrals see it with its exact solid angle, lighting only normals facing −y.
    let omega_sr = texel_solid_angle_sr(row, W, H);
    let integral = probe.sphere_integral();
    assert!(close3(integral, HOT.map(|l| l as f64 * omega_sr), 1e-15), "{integral:?}");
    let e = probe.irradiance([0.0, -1.0, 0.0]);
    assert!(close3(e, HOT.map(|l| l as f64 * omega_sr), 1e-15), "{e:?}");
    assert_eq!(probe.irradiance([0.0, 1.0, 0.0]), [0.0; 3]);

    // R_env: spinning the environment a quarter turn counter-clockwise moves the −y
    // feature to board +x.
    let r_env = EnvRotation::spin(PI / 2.0).expect("spin");
    let seen_from = r_env.to_board(d);
    assert!(close3(seen_from, [1.0, 0.0, 0.0], 1e-15), "{seen_from:?}");
    assert_eq!(probe.lookup(r_env.to_probe([1.0, 0.0, 0.0])), Some(HOT.map(f64::from)));
}

#[test]
fn single_hot_texel_sits_at_the_same_place_in_the_exr_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("hot.exr");
    let (row, col) = (3, 50);
    write_probe_exr(&path, &hot_probe(row, col), ExrPrecision::F32).expect("write");
    // Read with the exr crate directly, not our reader: the file's row 0 is the top.
    let image = exr::prelude::read_first_rgba_layer_from_file(
        &path,
        |res, _| vec![vec![[0.0f32; 3]; res.0]; res.1],
        |px: &mut Vec<Vec<[f32; 3]>>, p, (r, g, b, _a): (f32, f32, f32, f32)| px[p.1][p.0] = [r, g, b],
    )
    .expect("exr reads it");
    let pixels = &image.layer_data.channel_data.pixels;
    assert_eq!(pixels[row][col], HOT);
    let hot_count = pixels.iter().flatten().filter(|p| **p != [0.0; 3]).count();
    assert_eq!(hot_count, 1);
}

fn patterned_probe() -> LatLongProbe {
    // Awkward values: subnormals, large, exact zero, fractional.
    let rgb = (0..W * H)
        .map(|i| {
            let x = i as f32;
            [x * 0.123_456_79, 1.0e-40 * (i % 7) as f32, 6.0e4 + x.sqrt()]
        })
        .collect();
    LatLongProbe::new(W, H, rgb).expect("shape")
}

#[test]
fn exr_round_trip_is_bit_for_bit_in_f32() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("probe.exr");
    let probe = patterned_probe();
    write_probe_exr(&path, &probe, ExrPrecision::F32).expect("write");
    let back = read_probe_exr(&path).expect("read");
    assert_eq!((back.width(), back.height()), (W, H));
    let bits = |p: &LatLongProbe| p.rgb().iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back), bits(&probe));
    assert!(!dir.path().join("probe.exr.partial").exists());
}

#[test]
fn exr_half_round_trip_is_exact_to_half_precision() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("half.exr");
    let probe = LatLongProbe::from_fn(8, 4, |d| [d[2] + 1.0, 0.25, 1000.0]).expect("shape");
    write_probe_exr(&path, &probe, ExrPrecision::F16).expect("write");
    let back = read_probe_exr(&path).expect("read");
    for (a, b) in probe.rgb().iter().zip(back.rgb()) {
        for ch in 0..3 {
            let want = exr::prelude::f16::from_f32(a[ch]).to_f32();
            assert_eq!(b[ch], want);
        }
    }
    let too_big = LatLongProbe::constant(8, 4, [1.0e6, 0.0, 0.0]).expect("shape");
    let err = write_probe_exr(&path, &too_big, ExrPrecision::F16).expect_err("overflow");
    assert!(err.to_string().contains("half.exr"), "{err}");
}

#[test]
fn rgba_exr_from_another_writer_is_read_and_alpha_ignored() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("rgba.exr");
    exr::prelude::write_rgba_file(&path, 8, 4, |x, y| (x as f32, y as f32, 0.5f32, 0.25f32))
        .expect("write rgba");
    let probe = read_probe_exr(&path).expect("read");
    assert_eq!(probe.texel(3, 7), Some([7.0, 3.0, 0.5]));
}

#[test]
fn non_2_to_1_exr_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("square.exr");
    exr::prelude::write_rgb_file(&path, 16, 16, |_, _| (1.0f32, 1.0f32, 1.0f32)).expect("write");
    let err = read_probe_exr(&path).expect_err("square is not lat-long");
    let msg = err.to_string();
    assert!(msg.contains("square.exr") && msg.contains("2:1"), "{msg}");
}

#[test]
fn missing_and_garbage_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("nowhere.exr");
    let err = read_probe_exr(&missing).expect_err("missing");
    assert!(err.to_string().contains("nowhere.exr"), "{err}");
    let garbage = dir.path().join("garbage.exr");
    std::fs::write(&garbage, b"not an exr at all").expect("write");
    let err = read_probe_exr(&garbage).expect_err("garbage");
    assert!(matches!(err, ProbeError::Exr { .. }) && err.to_string().contains("garbage.exr"), "{err}");
}

#[test]
fn exr_with_nan_is_refused_or_sanitized_with_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("nan.exr");
    exr::prelude::write_rgb_file(&path, 8, 4, |x, y| {
        if (x, y) == (5, 2) { (f32::NAN, 1.0f32, -1.0f32) } else { (1.0f32, 1.0f32, 1.0f32) }
    })
    .expect("write");
    let err = read_probe_exr(&path).expect_err("NaN refused");
    let msg = err.to_string();
    assert!(msg.contains("nan.exr") && msg.contains("row 2 col 5"), "{msg}");
    let (probe, report) = read_probe_exr_sanitized(&path).expect("sanitized");
    assert_eq!((report.nan_count, report.negative_count), (1, 1));
    assert_eq!(probe.texel(2, 5), Some([0.0, 1.0, 0.0]));
}

#[test]
fn bad_texels_are_counted_with_their_first_position() {
    let mut probe = LatLongProbe::constant(8, 4, [1.0; 3]).expect("shape");
    probe.rgb_mut()[8 + 3][1] = f32::NAN; // row 1, col 3, G
    probe.rgb_mut()[2 * 8][0] = f32::NAN; // row 2, col 0, R
    probe.rgb_mut()[3 * 8 + 7][2] = -0.5; // row 3, col 7, B
    probe.rgb_mut()[0][0] = f32::INFINITY;
    probe.rgb_mut()[1][0] = -0.0; // not negative radiance
    let err = probe.validate("test probe").expect_err("bad texels");
    assert!(err.to_string().starts_with("test probe: 2 NaN"), "{err}");
    let report = probe.sanitize();
    assert_eq!(report.nan_count, 2);
    assert_eq!(report.first_nan, Some(TexelPosition { row: 1, col: 3, channel: 1 }));
    assert_eq!(report.infinite_count, 1);
    assert_eq!(report.first_infinite, Some(TexelPosition { row: 0, col: 0, channel: 0 }));
    assert_eq!(report.negative_count, 1);
    assert_eq!(report.first_negative, Some(TexelPosition { row: 3, col: 7, channel: 2 }));
    assert!(probe.texel_report().is_clean());
    assert_eq!(probe.texel(1, 3), Some([1.0, 0.0, 1.0]));
    assert!(probe.validate("test probe").is_ok());
}

#[test]
fn probe_shape_is_checked() {
    assert!(matches!(LatLongProbe::new(10, 4, vec![[0.0; 3]; 40]), Err(ProbeError::Shape { .. })));
    assert!(matches!(LatLongProbe::new(8, 4, vec![[0.0; 3]; 31]), Err(ProbeError::Shape { .. })));
    assert!(matches!(LatLongProbe::new(0, 0, vec![]), Err(ProbeError::Shape { .. })));
}

#[test]
fn cosine_probe_sampled_at_512x256_matches_exact_integrals() {
    let analytic = CosineProbe::new([1.0, 2.0, 0.7], [0.8, -2.0, 0.1]).expect("a >= |b|");
    let probe = analytic.to_latlong(512, 256).expect("shape");
    let got = probe.sphere_integral();
    let want = analytic.sphere_integral();
    for ch in 0..3 {
        assert!(((got[ch] - want[ch]) / want[ch]).abs() < 1e-3, "ch {ch}: {got:?} vs {want:?}");
    }
    // The b term cancels in the full integral; irradiance sees it.
    for n in [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.6, 0.0, 0.8]] {
        let got = probe.irradiance(n);
        let want = analytic.irradiance(n);
        for ch in 0..3 {
            assert!(((got[ch] - want[ch]) / want[ch]).abs() < 1e-3, "n {n:?} ch {ch}: {got:?} vs {want:?}");
        }
    }
    // E(up) − E(−up) = 4π b / 3, independent of a.
    let diff = analytic.irradiance([0.0, 0.0, 1.0])[0] - analytic.irradiance([0.0, 0.0, -1.0])[0];
    assert!((diff - 4.0 * PI * 0.8 / 3.0).abs() < 1e-12);
}

#[test]
fn cosine_probe_irradiance_formula_matches_brute_force_quadrature() {
    // Independent of the lat-long sampling: a fine midpoint rule in (μ, φ) about n.
    let analytic = CosineProbe::with_up([1.0; 3], [0.9; 3], [0.3, -0.4, 0.5]).expect("valid");
    let n = [0.0, 0.6, 0.8];
    // Orthonormal frame around n.
    let t = [1.0, 0.0, 0.0];
    let b = [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]];
    let (m, k) = (400, 400);
    let mut e = 0.0;
    for i in 0..m {
        let mu = (i as f64 + 0.5) / m as f64;
        let s = (1.0 - mu * mu).sqrt();
        for j in 0..k {
            let phi = 2.0 * PI * (j as f64 + 0.5) / k as f64;
            let d = [0, 1, 2].map(|c| mu * n[c] + s * (phi.cos() * t[c] + phi.sin() * b[c]));
            e += analytic.radiance(d)[0] * mu;
        }
    }
    e *= 2.0 * PI / (m * k) as f64;
    let want = analytic.irradiance(n)[0];
    assert!((e - want).abs() / want < 1e-5, "{e} vs {want}");
}

#[test]
fn uniform_probe_integrals_are_exact_and_sampled_matches() {
    let analytic = UniformProbe::new([2.0, 1.0, 0.0]).expect("valid");
    assert_eq!(analytic.sphere_integral(), [8.0 * PI, 4.0 * PI, 0.0]);
    assert_eq!(analytic.irradiance([0.0, 0.0, 1.0]), [2.0 * PI, PI, 0.0]);
    let probe = analytic.to_latlong(64, 32).expect("shape");
    assert!(close3(probe.sphere_integral(), analytic.sphere_integral(), 1e-9));
    assert!(UniformProbe::new([-1.0, 0.0, 0.0]).is_err());
    assert!(CosineProbe::new([1.0; 3], [1.5; 3]).is_err(), "a < |b| makes negative radiance");
}

#[test]
fn lookup_wraps_in_u_and_clamps_in_v() {
    // Column 0 is 1, the last column 3: halfway across the seam is their mean.
    let (w, h) = (8, 4);
    let rgb = (0..w * h)
        .map(|i| match i % w {
            0 => [1.0; 3],
            7 => [3.0; 3],
            _ => [0.0; 3],
        })
        .collect();
    let probe = LatLongProbe::new(w, h, rgb).expect("shape");
    let at_seam = probe.lookup_uv(0.0, 0.5);
    assert!(close3(at_seam, [2.0; 3], 1e-12), "{at_seam:?}");
    assert!(close3(probe.lookup_uv(1.0, 0.5), at_seam, 1e-12));
    assert!(close3(probe.lookup_uv(-1.0, 0.5), at_seam, 1e-12));
    // Above the first row's centre, v clamps: the zenith reads row 0.
    let rows: Vec<[f32; 3]> = (0..w * h).map(|i| [(i / w) as f32; 3]).collect();
    let probe = LatLongProbe::new(w, h, rows).expect("shape");
    assert_eq!(probe.lookup([0.0, 0.0, 1.0]), Some([0.0; 3]));
    assert_eq!(probe.lookup([0.0, 0.0, -1.0]), Some([3.0; 3]));
    assert!(close3(probe.lookup_uv(0.3, 0.5), [1.5; 3], 1e-12));
    assert_eq!(probe.lookup([0.0; 3]), None);
}

#[test]
fn flipped_u_converts_to_the_mirrored_convention() {
    let probe = hot_probe(H / 2, H / 2);
    let flipped = probe.flipped_u();
    // u = 0.25 (−y) becomes u = 0.75 (+y); flipping twice restores it.
    assert_eq!(flipped.lookup([0.0, 1.0, 0.0]), Some(HOT.map(f64::from)));
    assert_eq!(flipped.flipped_u(), probe);
}

#[test]
fn a_blender_studiolight_reads_and_its_bad_texels_are_reported() {
    // Debian's blender-data (scripts/setup.sh installs it: the SLF figures use this
    // probe). A real DWAB float file decodes to a 2:1 probe; its few slightly negative
    // texels (lossy compression) are refused by the strict reader, and the sanitising
    // reader zeroes them and says how many and where.
    let path = std::path::Path::new("/usr/share/blender/datafiles/studiolights/world/courtyard.exr");
    assert!(path.exists(), "{} is missing: run scripts/setup.sh (blender-data)", path.display());
    let strict = read_probe_exr(path);
    let (probe, report) = read_probe_exr_sanitized(path).expect("studiolight reads");
    assert_eq!(probe.width(), 2 * probe.height());
    assert!(probe.sphere_integral().iter().all(|x| *x > 0.0));
    if report.is_clean() {
        assert!(strict.is_ok(), "a clean file must pass the strict reader");
    } else {
        assert!(strict.is_err(), "the strict reader must refuse what the sanitiser had to fix");
        assert!(report.first_negative.is_some() || report.first_nan.is_some() || report.first_infinite.is_some());
    }
}
