//! Tests of the figures (figures.rs), the fast paths (occluders.rs, pixel_brdf.rs),
//! restricted renders (mask.rs) and mirrored spheres (mirror.rs).

use std::time::Instant;

use vilcap_scene::material::Material;
use vilcap_scene::mesh::builtin::{default_object, torus};
use vilcap_scene::probe::{direction_from_uv, EnvRotation};

use super::occluders::Occluders;
use super::options::PointBrdf;
use super::pixel_brdf::{PixelBrdf, RowCache};
use super::*;
use crate::geometry::vec3::{dot, normalized};
use crate::geometry::{Bvh, Camera, Ray};

/// Deterministic directions spread over the sphere (Fibonacci lattice).
fn fibonacci(n: usize) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            [r * phi.cos(), r * phi.sin(), z]
        })
        .collect()
}

#[test]
fn preview_is_within_one_percent_of_reference() {
    let a = ground_truth_preview_rel_error(32).unwrap();
    eprintln!("{a:?}");
    assert!(a.object_pixels > 200, "{a:?}");
    assert!(a.preview_cells < a.reference_cells, "Preview must be the cheaper light: {a:?}");
    assert!(a.rel_error > 0.0 && a.rel_error < 0.01, "{a:?}");
}

#[test]
fn the_reference_light_error_is_within_its_bound() {
    let e = ground_truth_reference_mc_rel_error(20, DEFAULT_LIGHT_ROWS, 1).unwrap();
    eprintln!("{e:?}");
    assert!(e.object_pixels > 80, "{e:?}");
    assert!(e.rel_error > 0.0 && e.rel_error < 0.002, "{e:?}");
    assert_eq!(e.pixel_rel_error, 0.0, "one ray per pixel is the deterministic centre");
    // A coarse grid is measurably worse: the figure can fail.
    let coarse = ground_truth_reference_mc_rel_error(20, 8, 1).unwrap();
    assert!(coarse.rel_error > 2.0 * e.rel_error, "{coarse:?} vs {e:?}");
}

#[test]
fn a_hot_texel_lands_in_the_mirror_where_the_convention_says() {
    let check = probe_convention_offset_px().unwrap();
    eprintln!("{check:?}");
    assert!(check.offset_px < 0.5, "{check:?}");
    // The same prediction with u mirrored (Blender's convention) or without R_env is
    // far off: the check sees both.
    let spin = EnvRotation::spin(0.9).unwrap();
    let flipped = probe_convention_check_with(&spin, &spin, |u, v| direction_from_uv(1.0 - u, v)).unwrap();
    assert!(flipped.offset_px > 3.0, "{flipped:?}");
    let unrotated = probe_convention_check_with(&spin, &EnvRotation::default(), direction_from_uv).unwrap();
    assert!(unrotated.offset_px > 3.0, "{unrotated:?}");
}

#[test]
fn mirror_point_bisects_the_view_and_light_directions() {
    let sphere = MirrorSphere::new([0.01, -0.02, 0.03], 0.05, MirrorReflectance::Perfect).unwrap();
    let eye = [0.4, 0.1, 0.2];
    let light = normalized([-0.2, 1.0, 0.4]).unwrap();
    let x = mirror_point_m(&sphere, eye, light).unwrap();
    let n = normalized(crate::geometry::vec3::sub(x, sphere.centre_m)).unwrap();
    let view = normalized(crate::geometry::vec3::sub(eye, x)).unwrap();
    // The reflection of the incoming ray (from the eye) is the light direction.
    let d = view.map(|v| -v);
    let r = [0, 1, 2].map(|k| d[k] - 2.0 * dot(d, n) * n[k]);
    assert!((dot(r, light) - 1.0).abs() < 1e-12, "{r:?} vs {light:?}");
    assert!(MirrorSphere::new([0.0; 3], 0.0, MirrorReflectance::Perfect).is_err());
    assert!(MirrorSphere::new([0.0; 3], 1.0, MirrorReflectance::Schlick { f0: [1.5, 0.0, 0.0] }).is_err());
    assert!(MirrorSphere::new([f64::NAN, 0.0, 0.0], 1.0, MirrorReflectance::Perfect).is_err());
}

fn restricted_scene_render(mask: Option<DirectionMask<'_>>) -> Image {
    let material = Material::new([0.55, 0.42, 0.30], [0.04; 3], 0.25).unwrap();
    let probe = preview_scene_probe(32).unwrap();
    let cam = preview_scene_camera(16).unwrap();
    let o = RenderOptions { light_rows: 16, samples_per_pixel: 2, seed: 3, ..RenderOptions::default() };
    render_ground_truth(&default_object(), Surface::Material(&material), &probe, &EnvRotation::spin(0.4).unwrap(), &cam, &o, mask).unwrap()
}

#[test]
fn full_is_restricted_plus_its_complement_and_an_empty_mask_is_black() {
    let mask = LatLongMask::from_fn(64, 32, |d| d[0] + 0.4 * d[2] > 0.1).unwrap();
    let complement = mask.complement();
    assert!(mask.lit_texels() > 0 && complement.lit_texels() > 0);
    assert_eq!(mask.lit_texels() + complement.lit_texels(), 64 * 32);
    let full = restricted_scene_render(None);
    let lit = restricted_scene_render(Some(&|d| mask.allows(d)));
    let dark = restricted_scene_render(Some(&|d| complement.allows(d)));
    let peak = full.rgb.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
    assert!(peak > 0.0);
    let (mut worst, mut both_lit) = (0.0f64, 0);
    for i in 0..full.rgb.len() {
        for c in 0..3 {
            worst = worst.max((lit.rgb[i][c] + dark.rgb[i][c] - full.rgb[i][c]).abs());
        }
        if lit.rgb[i][0] > 0.01 * peak && dark.rgb[i][0] > 0.01 * peak {
            both_lit += 1;
        }
    }
    assert!(worst <= 1e-12 * peak, "{worst} against a peak of {peak}");
    assert!(both_lit > 10, "both halves must light the object: {both_lit}");
    let empty = LatLongMask::new(4, 2, vec![false; 8]).unwrap();
    let black = restricted_scene_render(Some(&|d| empty.allows(d)));
    assert!(black.rgb.iter().all(|p| *p == [0.0; 3]));
    assert!(LatLongMask::new(3, 2, vec![false; 6]).is_err());
}

#[test]
fn occluders_agree_with_the_geometry_bvh() {
    let dirs = fibonacci(400);
    let mut total_occluded = 0;
    for mesh in [default_object(), torus(0.04, 0.015, 64, 32)] {
        let bvh = Bvh::build(&mesh).unwrap();
        let size_m = mesh.bounding_box().unwrap().diagonal_m();
        let occ = Occluders::build(&mesh, 1e-9 * size_m);
        let cam = Camera::look_at(12, 12, 0.6, [0.05, -0.06, 0.12], [0.0; 3], [0.0, 0.0, 1.0]).unwrap();
        let (mut checked, mut mismatched, mut occluded) = (0, 0, 0);
        let mut scratch = Vec::new();
        for row in 0..12 {
            for col in 0..12 {
                let Some(hit) = bvh.closest_hit(&cam.ray_through_pixel(col as f64, row as f64).unwrap()) else { continue };
                let origin = bvh.shadow_origin(&hit);
                let n = hit.shading_normal;
                let point = occ.for_point(origin, n, &mut scratch);
                for &d in &dirs {
                    if dot(d, n) < 0.01 {
                        continue;
                    }
                    let want = bvh.occluded_between(&Ray::new(origin, d).unwrap(), 1e-9 * size_m, f64::INFINITY);
                    checked += 1;
                    occluded += usize::from(want);
                    mismatched += usize::from(point.occluded(d) != want);
                }
            }
        }
        assert!(checked > 5000, "{checked}");
        assert_eq!(mismatched, 0, "{mismatched} of {checked}");
        total_occluded += occluded;
    }
    assert!(total_occluded > 100, "the test must see shadows: {total_occluded}");
}

#[test]
fn the_pixel_brdf_is_the_material() {
    let mut cache = RowCache::default();
    let dirs = fibonacci(60);
    let n = normalized([0.3, -0.2, 0.9]).unwrap();
    for (albedo, f0, alpha) in [([0.8, 0.5, 0.2], [0.04; 3], 0.25), ([1.0; 3], [0.9, 0.5, 0.1], 0.013), ([0.3; 3], [0.0; 3], 0.9)] {
        let m = Material::new(albedo, f0, alpha).unwrap();
        let point = PointBrdf::Material(m);
        for &wo in dirs.iter().filter(|d| dot(**d, n) > 0.0) {
            let fast = PixelBrdf::new(&point, n, wo, &mut cache);
            for &wi in dirs.iter().filter(|d| dot(**d, n) > 0.0) {
                let want = point.eval(n, wi, wo);
                let got = fast.eval(wi, dot(n, wi));
                for c in 0..3 {
                    assert!((got[c] - want[c]).abs() <= 1e-9 * want[c].max(1.0), "α {alpha}: {got:?} vs {want:?}");
                }
            }
        }
    }
    let lambert = PointBrdf::Lambertian([0.5; 3]);
    let fast = PixelBrdf::new(&lambert, n, n, &mut cache);
    assert_eq!(fast.eval(n, 1.0), lambert.eval(n, n, n));
}

#[test]
#[ignore = "figures at bench size: cargo test --release -p vilcap-twin --lib figures_at_bench_size -- --ignored --nocapture"]
fn figures_at_bench_size() {
    let t = Instant::now();
    let p = ground_truth_preview_secs(512).unwrap();
    eprintln!("preview timing: {p:?} in {:?}", t.elapsed());
    let t = Instant::now();
    let a = ground_truth_preview_rel_error(128).unwrap();
    eprintln!("preview vs reference: {a:?} in {:?}", t.elapsed());
    let t = Instant::now();
    let e = ground_truth_reference_mc_rel_error(48, DEFAULT_LIGHT_ROWS, 16).unwrap();
    eprintln!("reference error: {e:?} in {:?}", t.elapsed());
    eprintln!("convention: {:?}", probe_convention_offset_px().unwrap());
}

#[test]
fn shadow_maps_agree_with_shadow_rays_away_from_grazing_light() {
    use super::shadow_maps::{DimScratch, ShadowMaps};
    // The torus's inner side is shadowed well above grazing incidence.
    let mesh = torus(0.04, 0.015, 64, 32);
    let bvh = Bvh::build(&mesh).unwrap();
    let size_m = mesh.bounding_box().unwrap().diagonal_m();
    let dirs = fibonacci(300);
    // Every fifth direction also gets a fine, filtered map.
    let bright: Vec<bool> = (0..dirs.len()).map(|j| j % 5 == 0).collect();
    let fine_dirs: Vec<[f64; 3]> = dirs.iter().zip(&bright).filter(|(_, &b)| b).map(|(&d, _)| d).collect();
    let fine_of_cell: Vec<Option<usize>> = bright.iter().scan(0, |k, &b| Some(b.then(|| (*k, *k += 1).0))).collect();
    let maps = ShadowMaps::build(&mesh, &dirs, &fine_dirs, &fine_of_cell, 2);
    let cam = Camera::look_at(24, 24, 0.6, [0.05, -0.06, 0.12], [0.0; 3], [0.0, 0.0, 1.0]).unwrap();
    let (mut checked, mut wrong, mut shadowed) = (0usize, 0.0f64, 0usize);
    let (mut vis, mut scratch) = (Vec::new(), DimScratch::default());
    let weight = vec![1.0f32; dirs.len()];
    for row in 0..24 {
        for col in 0..24 {
            let Some(hit) = bvh.closest_hit(&cam.ray_through_pixel(col as f64, row as f64).unwrap()) else { continue };
            let origin = bvh.shadow_origin(&hit);
            let c = maps.centre_m();
            let q = [0, 1, 2].map(|k| (origin[k] - c[k]) as f32);
            maps.cell_visibility(q, hit.geometric_normal.map(|x| x as f32), &weight, &mut vis, &mut scratch);
            for (j, &d) in dirs.iter().enumerate() {
                // Away from grazing incidence, where the maps' bias is small.
                if dot(d, hit.shading_normal) < 0.3 || dot(d, hit.geometric_normal) < 0.3 {
                    continue;
                }
                let blocked = bvh.occluded_between(&Ray::new(origin, d).unwrap(), 1e-9 * size_m, f64::INFINITY);
                checked += 1;
                shadowed += usize::from(blocked);
                wrong += (f64::from(vis[j]) - if blocked { 0.0 } else { 1.0 }).abs();
            }
        }
    }
    eprintln!("{checked} rays, {shadowed} shadowed, mean |V_map − V_ray| {}", wrong / checked as f64);
    assert!(checked > 10_000 && shadowed > 300, "the test must see shadows: {checked}, {shadowed}");
    // Only rays near a shadow edge (within a texel) may differ.
    assert!(wrong / (checked as f64) < 0.01, "{wrong} of {checked}");
}
