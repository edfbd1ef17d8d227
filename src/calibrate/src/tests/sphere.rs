//! Mirrored-sphere calibration on synthetic data: exact reflection geometry (screen
//! points and the dense map to rounding), centroid noise, the rim rule, an outlier, the
//! outline fit (and how a radius error moves it), blobs and their code; refusals.

use crate::{
    block_frame_bits, block_lit_in_frame, calibrate_sphere_rays, decode_blocks, find_blobs, fit_sphere_limb, Blob, BlobConfig, BlockObservation, BlockOutcome, CalibrateError, LimbConfig, MonoImage,
    SphereRayConfig, SphereRayInput, DEFAULT_MAX_INCIDENCE_RAD,
};
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use vilcap_scene::calibration::CameraIntrinsics;
use vilcap_twin::geometry::Camera;
use vilcap_twin::hash::{splitmix64, unit_from_hash};

const RADIUS_M: f64 = 0.04;
const EYE_M: [f64; 3] = [0.35, 0.92, -0.25];
const PROJ_W: u32 = 1024;
/// The block grid's half-width in the image, as a share of the disc's radius.
const SPAN: f64 = 0.25;
const PROJ_H: u32 = 768;

/// The camera looking at the sphere (at the origin), its disc `disc_px` in radius.
fn camera(size_px: u32, disc_px: f64) -> Camera {
    let d = Vector3::from(EYE_M).norm();
    let f = disc_px / (RADIUS_M / d).asin().tan();
    Camera::look_at(size_px, size_px, 2.0 * (0.5 * f64::from(size_px) / f).atan(), EYE_M, [0.0; 3], [0.0, 0.0, 1.0]).unwrap()
}

fn projector() -> Camera {
    Camera::look_at(PROJ_W, PROJ_H, 2.0 * (384.0f64 / 1000.0).atan(), [0.0, -0.3, 0.45], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).unwrap()
}

/// The screen plane y = 1 m, z (its normal) toward the object (−y).
fn plane() -> Isometry3<f64> {
    let z = -Vector3::y();
    let y = Vector3::z();
    let x = y.cross(&z);
    Isometry3::from_parts(Translation3::new(0.0, 1.0, 0.0), UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]))))
}

/// The true screen point of projector pixel `p`: its ray met with the plane.
fn true_screen_point(p: [f64; 2]) -> Point3<f64> {
    let ray = projector().ray_through_pixel(p[0], p[1]).unwrap();
    let (o, d) = (Point3::from(ray.origin_m), Vector3::from(ray.dir));
    let t = (1.0 - o.y) / d.y;
    o + d * t
}

/// Blocks made forwards: camera pixels on a grid (± `span` of the disc radius around
/// its centre) traced to the sphere, reflected onto the plane, and the projector pixel
/// that lights that point.
fn forward_blocks(cam: &Camera, disc_px: f64, span: f64, n: usize) -> Vec<BlockObservation> {
    let c = cam.project([0.0; 3]).unwrap();
    let eye = Point3::from(cam.centre_m());
    let proj = projector();
    let mut out = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let u = [c[0] + span * disc_px * (2.0 * i as f64 / (n - 1) as f64 - 1.0), c[1] + span * disc_px * (2.0 * j as f64 / (n - 1) as f64 - 1.0)];
            let ray = cam.ray_through_pixel(u[0], u[1]).unwrap();
            let d = Vector3::from(ray.dir).normalize();
            let b = eye.coords.dot(&d);
            let disc = b * b - (eye.coords.norm_squared() - RADIUS_M * RADIUS_M);
            if disc < 0.0 {
                continue;
            }
            let x = eye + d * (-b - disc.sqrt());
            let nrm = x.coords / RADIUS_M;
            let r = d - nrm * (2.0 * d.dot(&nrm));
            if r.y <= 1e-6 {
                continue;
            }
            let s = x + r * ((1.0 - x.y) / r.y);
            let Some(p) = proj.project([s.x, s.y, s.z]) else { continue };
            if p[0] >= 0.0 && p[1] >= 0.0 && p[0] <= f64::from(PROJ_W - 1) && p[1] <= f64::from(PROJ_H - 1) {
                out.push(BlockObservation { projector_px: p, image_px: u });
            }
        }
    }
    out
}

fn input(cam: &Camera, blocks: Vec<BlockObservation>) -> SphereRayInput {
    SphereRayInput {
        intrinsics: cam.intrinsics(),
        sphere_centre_world_m: Point3::origin(),
        sphere_radius_m: RADIUS_M,
        world_from_plane: plane(),
        blocks,
        projector_width_px: PROJ_W,
        projector_height_px: PROJ_H,
        config: SphereRayConfig::default(),
    }
}

/// RMS and max angle from the origin between the map's and the true points, every 8 px
/// of the map's extent.
fn map_error_rad(fit: &crate::SphereRayFit) -> (f64, f64, usize) {
    let [x0, y0, x1, y1] = fit.extent_px;
    let (mut s2, mut mx, mut n) = (0.0, 0.0f64, 0usize);
    for y in (y0..=y1).step_by(8) {
        for x in (x0..=x1).step_by(8) {
            let p = [f64::from(x), f64::from(y)];
            let e = fit.geometry.screen_point_m(Point2::new(p[0], p[1])).unwrap();
            let a = e.coords.angle(&true_screen_point(p).coords);
            (s2, mx, n) = (s2 + a * a, mx.max(a), n + 1);
        }
    }
    ((s2 / n as f64).sqrt(), mx, n)
}

#[test]
fn exact_blocks_give_the_screen_points_and_the_map_to_rounding() {
    let cam = camera(1600, 300.0);
    let blocks = forward_blocks(&cam, 300.0, SPAN, 9);
    assert!(blocks.len() >= 40, "{} blocks reach the screen", blocks.len());
    let fit = calibrate_sphere_rays(&input(&cam, blocks.clone())).unwrap();
    assert_eq!(fit.blocks_used, blocks.len());
    assert_eq!((fit.blocks_masked, fit.blocks_missed, fit.blocks_dropped), (0, 0, 0));
    for b in &fit.blocks {
        let t = true_screen_point(b.projector_px);
        assert!((Point3::from(b.screen_point_m) - t).norm() < 1e-9, "{b:?} vs {t}");
        assert!(b.incidence_rad < 0.5 && b.residual_m < 1e-8);
    }
    // The dense map between the blocks (a homography is exact for a pinhole on a plane).
    let (rms, max, n) = map_error_rad(&fit);
    assert!(n > 1000, "{n}");
    // The map is stored in f32 (≈ 6e-8 m at 1 m).
    assert!(max < 1e-6, "max {max} rad");
    assert!(rms <= max);
    let map = fit.geometry.dense_map.as_ref().unwrap();
    assert_eq!((map.width_px, map.height_px), (PROJ_W, PROJ_H));
    // Outside the blocks' rectangle the map says nothing.
    let [x0, ..] = fit.extent_px;
    if x0 > 0 {
        assert!(map.sample(0, x0 - 1, fit.extent_px[1]).is_none_or(|v| v.is_nan()));
    }
    fit.geometry.validate().unwrap();
}

#[test]
fn centroid_noise_gives_a_small_ray_error_and_a_wrong_sphere_a_larger_one() {
    let cam = camera(1600, 300.0);
    let mut blocks = forward_blocks(&cam, 300.0, SPAN, 9);
    for (i, b) in blocks.iter_mut().enumerate() {
        for k in 0..2 {
            // ≈ N(0, 0.05 px) from a sum of uniforms.
            let g: f64 = (0..12).map(|m| unit_from_hash(splitmix64((i * 2 + k) as u64 * 31 + m))).sum::<f64>() - 6.0;
            b.image_px[k] += 0.05 * g;
        }
    }
    let fit = calibrate_sphere_rays(&input(&cam, blocks.clone())).unwrap();
    let (rms, _, _) = map_error_rad(&fit);
    assert!(rms > 1e-6, "noise must show: {rms}");
    assert!(rms.to_degrees() < 0.03, "{}°", rms.to_degrees());
    assert!(fit.residual_rms_m > 1e-6);
    // The sphere 5 mm off sideways: the error grows well past the noise's.
    let mut wrong = input(&cam, blocks);
    wrong.sphere_centre_world_m = Point3::new(0.005, 0.0, 0.0);
    let (rms_wrong, _, _) = map_error_rad(&calibrate_sphere_rays(&wrong).unwrap());
    assert!(rms_wrong > 5.0 * rms, "{rms_wrong} vs {rms}");
}

#[test]
fn the_rim_rule_masks_grazing_blocks() {
    let cam = camera(1600, 300.0);
    let mut blocks = forward_blocks(&cam, 300.0, SPAN, 9);
    let n_inner = blocks.len();
    // Blocks at 0.985 of the disc radius (incidence ≈ 80°): their projector pixel is
    // irrelevant to the rule; they sit at an inner block's.
    let c = cam.project([0.0; 3]).unwrap();
    for k in 0..8 {
        let phi = k as f64 * std::f64::consts::TAU / 8.0;
        blocks.push(BlockObservation { projector_px: blocks[k].projector_px, image_px: [c[0] + 0.985 * 300.0 * phi.cos(), c[1] + 0.985 * 300.0 * phi.sin()] });
    }
    // And two that miss the sphere.
    blocks.push(BlockObservation { projector_px: blocks[0].projector_px, image_px: [c[0] + 320.0, c[1]] });
    blocks.push(BlockObservation { projector_px: blocks[1].projector_px, image_px: [c[0], c[1] - 400.0] });
    let fit = calibrate_sphere_rays(&input(&cam, blocks.clone())).unwrap();
    assert_eq!(fit.blocks_masked, 8);
    assert_eq!(fit.blocks_missed, 2);
    assert_eq!(fit.blocks_used, n_inner);
    for b in fit.blocks.iter().filter(|b| b.outcome == BlockOutcome::Masked) {
        assert!(b.incidence_rad > DEFAULT_MAX_INCIDENCE_RAD, "{}", b.incidence_rad.to_degrees());
    }
    // With the rule at 89° they are used and, lying about their pixel, are outliers.
    let mut loose = input(&cam, blocks);
    loose.config.max_incidence_rad = 89f64.to_radians();
    let fit = calibrate_sphere_rays(&loose).unwrap();
    assert_eq!(fit.blocks_masked, 0);
    assert_eq!(fit.blocks_used + fit.blocks_dropped + fit.blocks_missed, n_inner + 10);
    // Now judged on their lines: at 80° the reflected line leaves away from the screen.
    assert!(fit.blocks[n_inner..n_inner + 8].iter().all(|b| b.outcome == BlockOutcome::Missed && b.incidence_rad > DEFAULT_MAX_INCIDENCE_RAD));
}

#[test]
fn a_gross_block_is_dropped_and_the_map_stays_exact() {
    let cam = camera(1600, 300.0);
    let mut blocks = forward_blocks(&cam, 300.0, SPAN, 9);
    blocks[20].image_px[0] += 15.0;
    let fit = calibrate_sphere_rays(&input(&cam, blocks)).unwrap();
    assert_eq!(fit.blocks_dropped, 1);
    assert_eq!(fit.blocks[20].outcome, BlockOutcome::Outlier);
    assert!(map_error_rad(&fit).1 < 1e-6);
}

#[test]
fn degenerate_input_is_refused() {
    let cam = camera(1600, 300.0);
    let blocks = forward_blocks(&cam, 300.0, SPAN, 9);
    let mut bad = input(&cam, blocks.clone());
    bad.sphere_radius_m = 0.0;
    assert!(matches!(calibrate_sphere_rays(&bad), Err(CalibrateError::InvalidInput { .. })));
    let mut bad = input(&cam, blocks.clone());
    bad.sphere_centre_world_m.x = f64::NAN;
    assert!(matches!(calibrate_sphere_rays(&bad), Err(CalibrateError::InvalidInput { .. })));
    let mut bad = input(&cam, blocks.clone());
    bad.blocks[3].projector_px = [2000.0, 10.0];
    assert!(matches!(calibrate_sphere_rays(&bad), Err(CalibrateError::InvalidInput { .. })));
    let bad = input(&cam, blocks[..4].to_vec());
    assert!(matches!(calibrate_sphere_rays(&bad), Err(CalibrateError::TooFewSamples { found: 4, .. })));
    // Nine blocks on one projector row: no homography.
    let row: Vec<BlockObservation> = blocks.iter().take(9).map(|b| BlockObservation { projector_px: [b.projector_px[0], 300.0], image_px: b.image_px }).collect();
    let collinear: Vec<BlockObservation> = (0..9).map(|k| BlockObservation { projector_px: [100.0 + 50.0 * k as f64, 300.0], image_px: row[k].image_px }).collect();
    assert!(matches!(calibrate_sphere_rays(&input(&cam, collinear)), Err(CalibrateError::DegenerateGeometry { .. })));
    let mut bad = input(&cam, blocks);
    bad.config.max_incidence_rad = 2.0;
    assert!(matches!(calibrate_sphere_rays(&bad), Err(CalibrateError::InvalidInput { .. })));
}

/// A pixel's area mean of the sphere (1 + small rim term) on a 0.1 backdrop, 6 × 6 sub-samples.
fn disc_image(cam: &Camera, half: u32, noise: f64) -> MonoImage {
    let c = cam.project([0.0; 3]).unwrap();
    let origin = [(c[0].round() as i64 - i64::from(half)) as u32, (c[1].round() as i64 - i64::from(half)) as u32];
    let size = 2 * half + 1;
    let eye = Vector3::from(cam.centre_m());
    let hit = |x: f64, y: f64| {
        let d = Vector3::from(cam.ray_through_pixel(x, y).unwrap().dir).normalize();
        let b = eye.dot(&d);
        b * b - (eye.norm_squared() - RADIUS_M * RADIUS_M) >= 0.0
    };
    let mut px = Vec::with_capacity((size * size) as usize);
    for j in 0..size {
        for i in 0..size {
            let (x, y) = (f64::from(origin[0] + i), f64::from(origin[1] + j));
            let n = 6;
            let cover = (0..n * n).filter(|k| hit(x - 0.5 + ((k % n) as f64 + 0.5) / n as f64, y - 0.5 + ((k / n) as f64 + 0.5) / n as f64)).count() as f64 / (n * n) as f64;
            let g = (0..12).map(|m| unit_from_hash(splitmix64(u64::from(j * size + i) * 17 + m))).sum::<f64>() - 6.0;
            px.push((1000.0 * (0.1 + 0.9 * cover) + noise * g) as f32);
        }
    }
    MonoImage::new(size, size, [f64::from(origin[0]), f64::from(origin[1])], px).unwrap()
}

#[test]
fn the_outline_gives_the_sphere_and_a_radius_error_moves_it_along_its_ray() {
    let disc_px = 120.0;
    let cam = camera(1200, disc_px);
    let k: CameraIntrinsics = cam.intrinsics();
    let image = disc_image(&cam, 150, 5.0);
    let config = LimbConfig { profiles: 720, ..LimbConfig::default() };
    let fit = fit_sphere_limb(&image, &k, RADIUS_M, &config).unwrap();
    let err = fit.centre_world_m.coords.norm();
    assert!(err < 3e-4, "centre off by {} mm", err * 1e3);
    assert!(fit.limb_points_used > 600, "{}", fit.limb_points_used);
    assert!((fit.unmasked_share - DEFAULT_MAX_INCIDENCE_RAD.sin().powi(2)).abs() < 0.02, "{}", fit.unmasked_share);
    // 1 % too large a radius: the centre lies 1 % further along the same ray.
    let big = fit_sphere_limb(&image, &k, RADIUS_M * 1.01, &config).unwrap();
    let eye = Point3::from(cam.centre_m());
    let expected = eye + (fit.centre_world_m - eye) * 1.01;
    assert!((big.centre_world_m - expected).norm() < 1e-6);
    assert!((big.centre_world_m - fit.centre_world_m).norm() > 5e-3);
}

#[test]
fn an_outline_cut_by_the_image_edge_or_a_flat_image_is_refused() {
    let cam = camera(1200, 120.0);
    let k = cam.intrinsics();
    let image = disc_image(&cam, 100, 0.0);
    assert!(matches!(fit_sphere_limb(&image, &k, RADIUS_M, &LimbConfig::default()), Err(CalibrateError::DegenerateGeometry { .. })));
    let flat = MonoImage::new(50, 50, [0.0; 2], vec![3.0; 2500]).unwrap();
    assert!(matches!(fit_sphere_limb(&flat, &k, RADIUS_M, &LimbConfig::default()), Err(CalibrateError::DegenerateGeometry { .. })));
    let image = disc_image(&cam, 150, 0.0);
    assert!(matches!(fit_sphere_limb(&image, &k, -1.0, &LimbConfig::default()), Err(CalibrateError::InvalidInput { .. })));
    assert!(MonoImage::new(10, 10, [0.0; 2], vec![0.0; 99]).is_err());
    assert!(MonoImage::new(2, 1, [0.0; 2], vec![0.0, f32::NAN]).is_err());
}

/// Gaussian blobs (σ 1.1 px) at sub-pixel positions on a sloped background with noise.
fn blob_image(centres: &[[f64; 2]], amplitude: &[f64]) -> MonoImage {
    let (w, h) = (240u32, 120u32);
    let mut px = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let mut v = 40.0 + 0.05 * f64::from(x);
            for (c, a) in centres.iter().zip(amplitude) {
                let r2 = (f64::from(x) - c[0]).powi(2) + (f64::from(y) - c[1]).powi(2);
                v += a * (-r2 / (2.0 * 1.1 * 1.1)).exp();
            }
            let g = (0..12).map(|m| unit_from_hash(splitmix64(u64::from(y * w + x) * 13 + m))).sum::<f64>() - 6.0;
            px.push((v + 2.0 * g) as f32);
        }
    }
    MonoImage::new(w, h, [100.0, 200.0], px).unwrap()
}

#[test]
fn blobs_are_found_at_their_sub_pixel_centres_with_a_threshold_each() {
    let centres: Vec<[f64; 2]> = (0..10).map(|k| [20.3 + 22.0 * k as f64, 30.0 + 5.7 * k as f64 + 0.37 * (k % 3) as f64]).collect();
    let amplitude: Vec<f64> = (0..10).map(|k| 150.0 + 400.0 * k as f64).collect();
    let image = blob_image(&centres, &amplitude);
    let blobs = find_blobs(&image, &BlobConfig::default()).unwrap();
    assert_eq!(blobs.len(), 10);
    let mut thresholds = Vec::new();
    for (c, a) in centres.iter().zip(&amplitude) {
        let b = blobs.iter().find(|b| (b.centroid_px[0] - 100.0 - c[0]).hypot(b.centroid_px[1] - 200.0 - c[1]) < 1.0).unwrap_or_else(|| panic!("no blob at {c:?}"));
        let e = (b.centroid_px[0] - 100.0 - c[0]).hypot(b.centroid_px[1] - 200.0 - c[1]);
        assert!(e < 0.06, "blob of {a} at {c:?}: {e} px off");
        thresholds.push(b.threshold);
    }
    // Each blob's threshold follows its own peak.
    assert!(thresholds[9] > 3.0 * thresholds[0], "{thresholds:?}");
    assert!(find_blobs(&image, &BlobConfig { threshold_fraction: 1.5, ..BlobConfig::default() }).is_err());
}

#[test]
fn blocks_are_named_by_their_code() {
    let n = 11;
    assert_eq!(block_frame_bits(n), 4);
    assert_eq!(block_frame_bits(81), 7);
    let blob = |x: f64, y: f64| Blob { centroid_px: [x, y], peak: 1.0, background: 0.0, threshold: 0.2, flux: 1.0, pixels_used: 9 };
    let at = |k: usize| [10.0 + 30.0 * (k % 4) as f64, 10.0 + 30.0 * (k / 4) as f64];
    let all: Vec<Blob> = (0..n).rev().map(|k| blob(at(k)[0], at(k)[1])).collect();
    let frames: Vec<Vec<Blob>> = (0..4).map(|b| (0..n).filter(|k| block_lit_in_frame(*k, b)).map(|k| blob(at(k)[0] + 0.2, at(k)[1] - 0.2)).collect()).collect();
    let decoded = decode_blocks(&all, &frames, n, 1.0).unwrap();
    assert_eq!(decoded.len(), n);
    for d in &decoded {
        let p = at(d.block);
        let lit = 1 + (0..4).filter(|b| block_lit_in_frame(d.block, *b)).count();
        assert_eq!(d.frames, lit);
        // The mean over the frames that lit it.
        assert!((d.centroid_px[0] - (p[0] + 0.2 * (lit - 1) as f64 / lit as f64)).abs() < 1e-12);
    }
    // A blob missed in one bit frame takes another block's code: both are dropped.
    let mut missing = frames.clone();
    missing[0].retain(|b| (b.centroid_px[0] - at(1)[0] - 0.2).hypot(b.centroid_px[1] - at(1)[1] + 0.2) > 0.5); // block 1 lost from bit 0
    assert_eq!(missing[0].len(), frames[0].len() - 1);
    let decoded = decode_blocks(&all, &missing, n, 1.0).unwrap();
    assert_eq!(decoded.len(), n - 2);
    assert!(decoded.iter().all(|d| d.block != 0 && d.block != 1));
    assert!(decode_blocks(&all, &frames[..3], n, 1.0).is_err());
}

#[test]
fn the_quadratic_correction_keeps_an_exact_map_and_needs_more_blocks() {
    let cam = camera(1600, 300.0);
    let blocks = forward_blocks(&cam, 300.0, SPAN, 9);
    let mut quad = input(&cam, blocks.clone());
    quad.config.model = crate::DenseModel::HomographyQuadratic;
    let fit = calibrate_sphere_rays(&quad).unwrap();
    assert!(map_error_rad(&fit).1 < 1e-6);
    let mut few = input(&cam, blocks[..12].to_vec());
    few.config.model = crate::DenseModel::HomographyQuadratic;
    assert!(matches!(calibrate_sphere_rays(&few), Err(CalibrateError::TooFewSamples { found: 12, need: 16, .. })));
    // The homography alone takes those twelve.
    let mut few = input(&cam, blocks[..12].to_vec());
    few.config.model = crate::DenseModel::Homography;
    assert!(calibrate_sphere_rays(&few).is_ok());
}
