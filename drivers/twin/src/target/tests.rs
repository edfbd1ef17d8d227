use super::*;
use crate::sensor::{FrameStamp, SensorModel};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vilcap_api::ClockTime;
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

fn camera(w: u32, h: u32, f: f64, cx: f64, cy: f64, distortion: [f64; 5]) -> CameraIntrinsics {
    CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: w,
        image_height_px: h,
        fx_px: f,
        fy_px: f,
        cx_px: cx,
        cy_px: cy,
        distortion_model: DistortionModel::PlumbBob,
        distortion_coefficients: distortion.to_vec(),
        camera_from_world: Pose::IDENTITY,
    }
}

/// 16 × 12 px, no distortion, f = 1000 px, principal point so that pixel corner `i`
/// lies on the ray `(i − 8) / 1000`: at 1 m, corners fall on a 1 mm grid.
fn pinhole() -> CameraIntrinsics {
    camera(16, 12, 1000.0, 7.5, 5.5, [0.0; 5])
}

/// A texture with a distinct value per texel, `n` × `m` texels of 1 mm from `origin`.
fn checker(n: u32, m: u32, origin_m: [f64; 2]) -> TargetTexture {
    TargetTexture {
        width_texels: n,
        height_texels: m,
        reflectance: (0..n * m).map(|k| 0.1 + 0.8 * ((k * 37) % 101) as f64 / 100.0).collect(),
        texel_size_m: 1e-3,
        origin_m,
        background_reflectance: 0.25,
    }
}

fn at_1m() -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, 1.0)
}

fn opts(psf: f64, threads: usize) -> TargetRenderOptions {
    TargetRenderOptions { psf_sigma_px: psf, threads }
}

#[test]
fn lens_map_inverts_the_distortion_at_every_corner() {
    let k = camera(64, 48, 60.0, 31.7, 24.2, [-0.12, 0.09, 3e-4, -2e-4, -0.02]);
    let lens = LensMap::new(&k).unwrap();
    for j in [0, 7, 48] {
        for i in [0, 13, 64] {
            let n = lens.corner(i, j);
            let p = k.project(&Point3::new(n[0], n[1], 1.0)).unwrap();
            assert!((p.x - (i as f64 - 0.5)).abs() < 1e-8 && (p.y - (j as f64 - 0.5)).abs() < 1e-8, "corner ({i}, {j}) → {p:?}");
        }
    }
    // Barrel distortion: the corners' true rays lie further out than the pinhole's.
    let n = lens.corner(0, 0);
    assert!(n[0] < (-0.5 - 31.7) / 60.0);
}

#[test]
fn a_fronto_parallel_print_aligned_with_the_pixels_is_reproduced_exactly() {
    let k = pinhole();
    let lens = LensMap::new(&k).unwrap();
    let tex = checker(16, 12, [-8e-3, -6e-3]);
    let img = render_target(&k, &lens, &at_1m(), &tex, &opts(0.0, 1)).unwrap();
    for (a, b) in img.pixels().iter().zip(&tex.reflectance) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn a_half_texel_shift_averages_neighbours() {
    let k = pinhole();
    let lens = LensMap::new(&k).unwrap();
    let tex = checker(17, 12, [-8.5e-3, -6e-3]);
    let img = render_target(&k, &lens, &at_1m(), &tex, &opts(0.0, 1)).unwrap();
    for y in 0..12usize {
        for x in 0..16usize {
            let want = 0.5 * (tex.reflectance[y * 17 + x] + tex.reflectance[y * 17 + x + 1]);
            assert!((img.pixels()[y * 16 + x] - want).abs() < 1e-9);
        }
    }
}

#[test]
fn footprint_means_are_exact_area_weights() {
    let tex = checker(2, 1, [0.0, 0.0]);
    // A triangle-free quad: a square over the two texels' seam, a quarter of it off the
    // print (y < 0).
    let quad = [[0.5e-3, -0.25e-3], [1.5e-3, -0.25e-3], [1.5e-3, 0.75e-3], [0.5e-3, 0.75e-3]];
    let want = 0.375 * tex.reflectance[0] + 0.375 * tex.reflectance[1] + 0.25 * tex.background_reflectance;
    assert!((tex.mean_over(&quad) - want).abs() < 1e-12);
    // A rotated square wholly in texel 1.
    let c = [1.5e-3, 0.5e-3];
    let r = 0.3e-3;
    let quad = [[c[0] - r, c[1]], [c[0], c[1] - r], [c[0] + r, c[1]], [c[0], c[1] + r]];
    assert!((tex.mean_over(&quad) - tex.reflectance[1]).abs() < 1e-12);
}

#[test]
fn threads_do_not_change_the_image_and_the_psf_keeps_a_flat_field_flat() {
    let k = camera(40, 30, 45.0, 19.3, 14.8, [-0.1, 0.02, 1e-4, 0.0, 0.0]);
    let lens = LensMap::new(&k).unwrap();
    let pose = Isometry3::from_parts(Translation3::new(0.002, -0.001, 0.05), UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.4));
    let tex = checker(20, 20, [-10e-3, -10e-3]);
    let one = render_target(&k, &lens, &pose, &tex, &opts(0.7, 1)).unwrap();
    let three = render_target(&k, &lens, &pose, &tex, &opts(0.7, 3)).unwrap();
    assert_eq!(one, three);
    let flat = TargetTexture { reflectance: vec![0.6; 400], background_reflectance: 0.6, ..tex };
    let img = render_target(&k, &lens, &pose, &flat, &opts(1.3, 2)).unwrap();
    assert!(img.pixels().iter().all(|v| (v - 0.6).abs() < 1e-12));
}

#[test]
fn a_target_behind_the_camera_is_background() {
    let k = pinhole();
    let lens = LensMap::new(&k).unwrap();
    let img = render_target(&k, &lens, &Isometry3::translation(0.0, 0.0, -1.0), &checker(16, 12, [-8e-3, -6e-3]), &opts(0.0, 1)).unwrap();
    assert!(img.pixels().iter().all(|v| *v == 0.25));
}

#[test]
fn bad_inputs_are_refused_by_name() {
    let k = pinhole();
    let lens = LensMap::new(&k).unwrap();
    let tex = checker(4, 4, [0.0, 0.0]);
    let other = camera(16, 12, 1001.0, 7.5, 5.5, [0.0; 5]);
    assert_eq!(render_target(&other, &lens, &at_1m(), &tex, &opts(0.0, 1)), Err(TargetError::LensMismatch));
    let bad = TargetTexture { reflectance: vec![0.5; 15], ..tex.clone() };
    assert!(matches!(render_target(&k, &lens, &at_1m(), &bad, &opts(0.0, 1)), Err(TargetError::Parameter { field: "reflectance", .. })));
    let bad = TargetTexture { texel_size_m: 0.0, ..tex.clone() };
    assert!(matches!(render_target(&k, &lens, &at_1m(), &bad, &opts(0.0, 1)), Err(TargetError::Parameter { field: "texel_size_m", .. })));
    assert!(matches!(render_target(&k, &lens, &at_1m(), &tex, &opts(-1.0, 1)), Err(TargetError::Parameter { field: "psf_sigma_px", .. })));
    let mut bad_k = pinhole();
    bad_k.fx_px = -1.0;
    assert!(matches!(LensMap::new(&bad_k), Err(TargetError::Intrinsics(_))));
    // A lens that folds over within the image cannot be inverted there.
    let folding = camera(16, 12, 10.0, 7.5, 5.5, [-2.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(matches!(LensMap::new(&folding), Err(TargetError::Undistort { .. })));
}

#[test]
fn a_shot_has_the_sensors_mean_is_seeded_and_vignetted() {
    let k = pinhole();
    let lens = LensMap::new(&k).unwrap();
    let flat = TargetTexture { reflectance: vec![0.5; 4], background_reflectance: 0.5, ..checker(2, 2, [0.0, 0.0]) };
    let reflectance = render_target(&k, &lens, &at_1m(), &flat, &opts(0.0, 1)).unwrap();
    let shot = TargetShot {
        sensor: SensorModel::reference(),
        exposure_secs: 0.01,
        white_photons_per_sec: 1e6,
        vignetting_at_corner: 0.2,
        seed: 5,
        threads: 2,
    };
    let irradiance = shot.irradiance(&reflectance).unwrap();
    let (w, h) = (16usize, 12usize);
    assert!((irradiance.pixels()[0] - 0.5e6 * 0.8).abs() < 1e-6, "corner: {}", irradiance.pixels()[0]);
    assert!(irradiance.pixels()[w * h - 1] == irradiance.pixels()[0]);
    let stamp = || FrameStamp { camera: "t".into(), sequence_number: 1, exposure_start: ClockTime::ZERO, received: ClockTime::ZERO, device_timestamp_secs: None };
    let a = shot.frame(&reflectance, stamp()).unwrap();
    assert_eq!(a, shot.frame(&reflectance, stamp()).unwrap());
    assert_ne!(a.samples, TargetShot { seed: 6, ..shot.clone() }.frame(&reflectance, stamp()).unwrap().samples);
    assert_eq!(a, TargetShot { threads: 1, ..shot.clone() }.frame(&reflectance, stamp()).unwrap());
    // The mean over the image is the sensor's prediction for the mean irradiance.
    let mean_photons = irradiance.pixels().iter().sum::<f64>() / (w * h) as f64;
    let s = &shot.sensor;
    let want = s.predicted_mean_counts(s.quantum_efficiency * mean_photons * 0.01 + s.dark_current_electrons_per_sec * 0.01).unwrap();
    let got = a.samples.iter().map(|v| *v as f64).sum::<f64>() / (w * h) as f64;
    // 192 photosites of ~2000 e: the mean's σ is ≈ 3 e ≈ 1.3 counts.
    assert!((got - want).abs() < 6.0, "{got} vs {want}");
    assert!(matches!(TargetShot { vignetting_at_corner: 1.0, ..shot }.irradiance(&reflectance), Err(TargetError::Parameter { field: "vignetting_at_corner", .. })));
}
