//! Tests of the ground-truth renders against exact answers (furnace, closed-form cell
//! integrals) and against themselves (threads, masks, modes).

use std::f64::consts::PI;
use std::time::Instant;

use vilcap_scene::material::Material;
use vilcap_scene::mesh::builtin::{default_object, torus, uv_sphere};
use vilcap_scene::probe::{AnalyticProbe, CosineProbe, EnvRotation, LatLongProbe, UniformProbe};

use super::*;
use crate::geometry::{Bvh, Camera};

fn camera(size: u32) -> Camera {
    Camera::look_at(size, size, 0.6, [0.12, -0.1, 0.11], [0.0; 3], [0.0, 0.0, 1.0]).unwrap()
}

#[test]
fn the_furnace_is_within_the_bound_at_a_small_size() {
    let t = Instant::now();
    let check = furnace_check(24).unwrap();
    eprintln!("furnace 24x24: {check:?} in {:?}", t.elapsed());
    assert!(check.object_pixels > 150, "{check:?}");
    assert!(check.uniform_rel_error < 0.003 && check.cosine_rel_error < 0.003, "{check:?}");
    assert_eq!(check.max_rel_error, check.uniform_rel_error.max(check.cosine_rel_error));
}

#[test]
fn the_furnace_fails_when_the_render_turns_the_probe_and_the_answer_does_not() {
    let spun = EnvRotation::spin(PI).unwrap();
    let wrong = furnace_check_with(&FurnaceSetup { render_env: spun, ..FurnaceSetup::new(16) }).unwrap();
    assert!(wrong.cosine_rel_error > 0.1, "a half turn of a tilted cosine probe must show: {wrong:?}");
    assert!(wrong.uniform_rel_error < 0.003, "a uniform probe cannot see a rotation: {wrong:?}");
    let both = furnace_check_with(&FurnaceSetup { render_env: spun, analytic_env: spun, ..FurnaceSetup::new(16) }).unwrap();
    assert!(both.max_rel_error < 0.003, "{both:?}");
}

#[test]
fn cell_integrals_are_exact_and_tile_the_sphere() {
    let (rows, cols) = (7usize, 14usize);
    let (mut omega, mut m_sum) = (0.0, [0.0; 3]);
    for r in 0..rows {
        for c in 0..cols {
            let b = [c as f64 / cols as f64, (c + 1) as f64 / cols as f64, r as f64 / rows as f64, (r + 1) as f64 / rows as f64];
            let (m, o) = cell_direction_integral(b[0], b[1], b[2], b[3]);
            omega += o;
            for k in 0..3 {
                m_sum[k] += m[k];
            }
            // Against a fine midpoint rule over the cell.
            let n = 200;
            let mut num = [0.0; 3];
            for i in 0..n {
                for j in 0..n {
                    let u = b[0] + (b[1] - b[0]) * (i as f64 + 0.5) / n as f64;
                    let v = b[2] + (b[3] - b[2]) * (j as f64 + 0.5) / n as f64;
                    let d = vilcap_scene::probe::direction_from_uv(u, v);
                    let w = (PI * v).sin() * (PI / rows as f64) * (2.0 * PI / cols as f64) / (n * n) as f64;
                    for k in 0..3 {
                        num[k] += d[k] * w;
                    }
                }
            }
            for k in 0..3 {
                assert!((num[k] - m[k]).abs() < 1e-5 * o, "cell ({r}, {c}) axis {k}: {num:?} vs {m:?}");
            }
        }
    }
    assert!((omega - 4.0 * PI).abs() < 1e-12, "{omega}");
    assert!(m_sum.iter().all(|x| x.abs() < 1e-12), "∫ω dω over the sphere is 0: {m_sum:?}");
    // The upper hemisphere: ∫ z dω = π.
    let (m, _) = cell_direction_integral(0.0, 1.0, 0.0, 0.5);
    assert!((m[2] - PI).abs() < 1e-12, "{m:?}");
}

#[test]
fn downsampling_a_latlong_probe_keeps_its_integral() {
    let probe = LatLongProbe::from_fn(96, 48, |d| [1.0 + d[0].max(0.0).powi(8) * 50.0, 0.5, 2.0 + d[2]]).unwrap();
    let want = probe.sphere_integral();
    for rows in [48, 16, 13, 5] {
        let grid = LightGrid::build(&probe, &EnvRotation::default(), rows, None).unwrap();
        assert_eq!(grid.rows, rows);
        let got = grid.cells.iter().fold([0.0; 3], |acc, c| [0, 1, 2].map(|k| acc[k] + c.radiance[k] * c.solid_angle_sr));
        for k in 0..3 {
            assert!((got[k] - want[k]).abs() < 1e-6 * want[k], "{rows} rows: {got:?} vs {want:?}");
        }
    }
    // Never upsampled past the source.
    assert_eq!(LightGrid::build(&probe, &EnvRotation::default(), 500, None).unwrap().rows, 48);
}

fn textured() -> vilcap_scene::material::SmoothTextureMaterial {
    vilcap_scene::material::SmoothTextureMaterial {
        albedo_a: [0.9, 0.2, 0.1],
        albedo_b: [0.1, 0.6, 0.8],
        alpha_a: 0.05,
        alpha_b: 0.6,
        f0: [0.04; 3],
        cycles_u: 3,
        cycles_v: 2,
    }
}

#[test]
fn the_image_is_the_same_for_any_thread_count() {
    let mesh = default_object();
    let material = textured();
    let probe = CosineProbe::with_up([1.0, 0.8, 0.6], [0.7, -0.5, 0.2], [0.3, 0.2, 1.0]).unwrap();
    let env = EnvRotation::spin(0.7).unwrap();
    let cam = camera(20);
    let render = |threads| {
        let o = RenderOptions { samples_per_pixel: 3, threads, seed: 42, light_rows: 12, ..RenderOptions::default() };
        render_ground_truth(&mesh, Surface::Material(&material), &AnalyticSource(&probe), &env, &cam, &o, None).unwrap()
    };
    let one = render(1);
    assert!(one.object_mask.iter().filter(|&&m| m).count() > 50);
    assert!(one.rgb.iter().any(|p| p[0] > 0.0), "something is lit");
    assert_eq!(one, render(3));
    assert_eq!(one, render(7));
    // A different seed moves the sub-pixel samples: some edge pixel changes.
    let o = RenderOptions { samples_per_pixel: 3, threads: 2, seed: 43, light_rows: 12, ..RenderOptions::default() };
    let other = render_ground_truth(&mesh, Surface::Material(&material), &AnalyticSource(&probe), &env, &cam, &o, None).unwrap();
    assert_ne!(one.rgb, other.rgb);
}

#[test]
fn a_mask_restricts_the_light() {
    let mesh = uv_sphere(0.04, 48, 24);
    let probe = UniformProbe::new([1.0; 3]).unwrap();
    let cam = camera(16);
    let o = RenderOptions { light_rows: 16, ..RenderOptions::default() };
    let surface = Surface::Lambertian { albedo: [0.5; 3] };
    let run = |mask: Option<DirectionMask<'_>>| {
        render_ground_truth(&mesh, surface, &AnalyticSource(&probe), &EnvRotation::default(), &cam, &o, mask).unwrap()
    };
    let full = run(None);
    let all = run(Some(&|_| true));
    let none = run(Some(&|_| false));
    let upper = run(Some(&|d: [f64; 3]| d[2] > 0.0));
    assert_eq!(full, all);
    assert!(none.rgb.iter().all(|p| *p == [0.0; 3]));
    let mut strictly_less = 0;
    for i in 0..full.rgb.len() {
        assert!(upper.rgb[i][0] <= full.rgb[i][0] + 1e-12);
        if full.object_mask[i] && upper.rgb[i][0] < 0.99 * full.rgb[i][0] {
            strictly_less += 1;
        }
    }
    assert!(strictly_less > 10, "the lower half of the sky lit some of what the camera sees");
}

#[test]
fn a_torus_shadows_itself() {
    let mesh = torus(0.04, 0.015, 96, 48);
    let bvh = Bvh::build(&mesh).unwrap();
    let probe = UniformProbe::new([1.0; 3]).unwrap();
    // From above at an angle, so the inner side of the ring is in view.
    let cam = Camera::look_at(24, 24, 0.7, [0.05, -0.06, 0.12], [0.0; 3], [0.0, 0.0, 1.0]).unwrap();
    let o = RenderOptions { light_rows: 16, ..RenderOptions::default() };
    let img = render_ground_truth_with_bvh(&bvh, Surface::Lambertian { albedo: [1.0; 3] }, &AnalyticSource(&probe), &EnvRotation::default(), &cam, &o, None)
        .unwrap();
    // Unshadowed, a white Lambertian surface under L = 1 has L_o = 1 everywhere.
    let lit: Vec<f64> = img.rgb.iter().zip(&img.object_mask).filter(|(_, &m)| m).map(|(p, _)| p[0]).collect();
    assert!(lit.len() > 100);
    assert!(lit.iter().all(|&l| l <= 1.0 + 2e-3), "no pixel brighter than the furnace");
    let shadowed = lit.iter().filter(|&&l| l < 0.9).count();
    assert!(shadowed > 10, "the inner side must be shadowed: {shadowed} of {}", lit.len());
    assert!(lit.iter().filter(|&&l| l > 0.99).count() > 10, "the outer side is not");
}

#[test]
fn preview_is_close_to_reference_and_cheaper() {
    let mesh = uv_sphere(0.04, 48, 24);
    let material = Material::new([0.7, 0.5, 0.3], [0.04; 3], 0.3).unwrap();
    let probe = CosineProbe::new([1.0; 3], [0.8; 3]).unwrap();
    let cam = camera(16);
    let run = |mode| {
        let o = RenderOptions { mode, light_rows: 32, ..RenderOptions::default() };
        render_ground_truth(&mesh, Surface::Material(&material), &AnalyticSource(&probe), &EnvRotation::default(), &cam, &o, None).unwrap()
    };
    let (p, r) = (run(RenderMode::Preview), run(RenderMode::Reference));
    assert_eq!(p.object_mask, r.object_mask);
    let mut worst = 0.0f64;
    for i in 0..p.rgb.len() {
        if r.object_mask[i] && r.rgb[i][0] > 0.05 {
            worst = worst.max((p.rgb[i][0] - r.rgb[i][0]).abs() / r.rgb[i][0]);
        }
    }
    assert!(worst > 0.0 && worst < 0.1, "{worst}");
}

#[test]
fn bad_options_are_errors() {
    let mesh = uv_sphere(0.04, 12, 6);
    let probe = UniformProbe::new([1.0; 3]).unwrap();
    let cam = camera(4);
    let s = Surface::Lambertian { albedo: [1.0; 3] };
    let env = EnvRotation::default();
    let src = AnalyticSource(&probe);
    let zero_spp = RenderOptions { samples_per_pixel: 0, ..RenderOptions::default() };
    assert!(matches!(render_ground_truth(&mesh, s, &src, &env, &cam, &zero_spp, None), Err(GroundTruthError::InvalidOption { .. })));
    let zero_rows = RenderOptions { light_rows: 0, ..RenderOptions::default() };
    assert!(render_ground_truth(&mesh, s, &src, &env, &cam, &zero_rows, None).is_err());
    let hot = Surface::Lambertian { albedo: [1.5, 0.0, 0.0] };
    assert!(render_ground_truth(&mesh, hot, &src, &env, &cam, &RenderOptions::default(), None).is_err());
    let bad_mesh = vilcap_scene::mesh::Mesh { positions_m: vec![[0.0; 3]], triangles: vec![[0, 0, 5]], ..Default::default() };
    assert!(matches!(render_ground_truth(&bad_mesh, s, &src, &env, &cam, &RenderOptions::default(), None), Err(GroundTruthError::Geometry(_))));
}

#[test]
fn the_max_albedo_figure_is_within_its_bound() {
    let (max_albedo, err) = max_albedo_check_with(8192);
    eprintln!("max albedo {max_albedo}, quadrature error {err}");
    assert!(max_albedo <= 1.0 + 1e-3, "{max_albedo}");
    assert!(max_albedo > 0.99, "a white material reaches 1: {max_albedo}");
    assert!(err.is_finite() && err < 3e-3, "{err}");
}

#[test]
#[ignore = "timing for the report: cargo test -p vilcap-twin --lib furnace_timing -- --ignored --nocapture"]
fn furnace_timing() {
    for size in [64, 256] {
        let t = Instant::now();
        let check = furnace_check(size).unwrap();
        eprintln!("furnace {size}x{size}: {check:?} in {:?}", t.elapsed());
        assert!(check.max_rel_error < 0.003);
    }
}

#[test]
fn analytic_and_latlong_sources_agree() {
    let probe = CosineProbe::new([1.0; 3], [0.5; 3]).unwrap();
    let ll = probe.to_latlong(64, 32).unwrap();
    let a = AnalyticSource(&probe);
    for (u0, v0) in [(0.1, 0.2), (0.7, 0.55), (0.0, 0.9)] {
        let x = a.cell_average(u0, u0 + 0.125, v0, v0 + 0.0625);
        let y = ll.cell_average(u0, u0 + 0.125, v0, v0 + 0.0625);
        assert!((x[0] - y[0]).abs() < 1e-3, "{x:?} vs {y:?}");
    }
    assert_eq!(a.native_rows(), None);
    assert_eq!(ll.native_rows(), Some(32));
    let _ = probe.irradiance([0.0, 0.0, 1.0]);
}


/// A view rendered over prepared Preview lights is the plain Preview render, bit for
/// bit, and the lights serve a second view as well.
#[test]
fn prepared_preview_lights_render_what_a_preview_render_does() {
    use crate::ground_truth::{prepare_preview_lights, render_ground_truth_scene, render_preview_prepared, GroundTruthScene, RenderMode, RenderOptions, Surface};
    let bvh = crate::geometry::Bvh::build(&vilcap_scene::mesh::builtin::default_object()).unwrap();
    let material = crate::ground_truth::preview_scene_material().unwrap();
    let probe = crate::ground_truth::preview_scene_probe(64).unwrap();
    let env = vilcap_scene::probe::EnvRotation::spin(0.4).unwrap();
    let scene = GroundTruthScene { bvh: &bvh, surface: Surface::Material(&material), probe: &probe, env: &env, mask: None, mirror_spheres: &[] };
    let options = RenderOptions { mode: RenderMode::Preview, ..RenderOptions::default() };
    let lights = prepare_preview_lights(&scene, &options).unwrap();
    for eye in [[0.15, -0.11, 0.08], [-0.12, 0.1, 0.09]] {
        let camera = crate::geometry::Camera::look_at(48, 48, 0.5, eye, [0.0; 3], [0.0, 0.0, 1.0]).unwrap();
        let plain = render_ground_truth_scene(&scene, &camera, &options).unwrap();
        let prepared = render_preview_prepared(&scene, &camera, &options, &lights).unwrap();
        assert!(plain.object_mask.iter().any(|m| *m));
        assert_eq!(plain.rgb, prepared.rgb, "view from {eye:?}");
    }
}
