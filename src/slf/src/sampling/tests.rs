use super::*;

/// A square grid of `n × n` vertices over `[−half, half]²` at height `z`, normal +z.
fn plane(n: usize, half: f64, z: f64, positions: &mut Vec<[f64; 3]>, normals: &mut Vec<[f64; 3]>, triangles: &mut Vec<[u32; 3]>) -> std::ops::Range<usize> {
    let first = positions.len();
    for j in 0..n {
        for i in 0..n {
            let s = |k: usize| -half + 2.0 * half * k as f64 / (n - 1) as f64;
            positions.push([s(i), s(j), z]);
            normals.push([0.0, 0.0, 1.0]);
        }
    }
    let at = |i: usize, j: usize| (first + j * n + i) as u32;
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    first..positions.len()
}

const W: usize = 200;
const H: usize = 200;

/// A big plane at z = 0 (wider than the image) and a small one at z = 0.5 in front of
/// it, seen from (0, 0, 5).
fn two_planes() -> (SurfaceGeometry, std::ops::Range<usize>, std::ops::Range<usize>) {
    let (mut p, mut n, mut t) = (Vec::new(), Vec::new(), Vec::new());
    let back = plane(49, 1.2, 0.0, &mut p, &mut n, &mut t);
    let front = plane(13, 0.3, 0.5, &mut p, &mut n, &mut t);
    (SurfaceGeometry::new(p, &n, t).unwrap(), back, front)
}

fn camera(eye: [f64; 3]) -> PinholeCamera {
    PinholeCamera {
        intrinsics: Intrinsics { fx: 500.0, fy: 500.0, cx: 99.5, cy: 99.5, width: W, height: H },
        camera_from_object: RigidTransform::look_at(eye, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]).unwrap(),
    }
}

/// A linear image: bilinear resampling must give it back exactly.
fn linear(x: f64, y: f64) -> [f64; 3] {
    [1.0 + 0.01 * x + 0.02 * y, 2.0 - 0.005 * x, 0.5 + 0.003 * y]
}

fn linear_image() -> Vec<[f32; 3]> {
    (0..W * H).map(|k| linear((k % W) as f64, (k / W) as f64).map(|v| v as f32)).collect()
}

fn pixel(cam: &PinholeCamera, p: [f64; 3]) -> (f64, f64) {
    let c = cam.camera_from_object.apply(p);
    let k = cam.intrinsics;
    (k.fx * c[0] / c[2] + k.cx, k.fy * c[1] / c[2] + k.cy)
}

fn total(s: &SamplingStats) -> usize {
    s.seen + s.outside + s.back_facing + s.occluded + s.invalid_pixels
}

#[test]
fn the_occluder_hides_what_lies_behind_it_and_nothing_else() {
    let (g, back, front) = two_planes();
    let cam = camera([0.0, 0.0, 5.0]);
    let rgb = linear_image();
    let valid = vec![true; W * H];
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    let stats = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: None }).unwrap();
    assert_eq!(total(&stats), g.vertex_count());
    assert!(stats.outside > 0 && stats.occluded > 0, "{stats:?}");
    assert_eq!(stats.back_facing, 0);
    // The occluder's outline in the image: |u − cx|, |v − cy| < 500 · 0.3 / 4.5.
    let edge = 500.0 * 0.3 / 4.5;
    let view = s.view(7);
    assert_eq!(view.image, 7);
    for v in back {
        let (u, w) = pixel(&cam, g.positions_m[v]);
        let (du, dv) = ((u - 99.5).abs(), (w - 99.5).abs());
        let inside_image = u > 0.0 && w > 0.0 && u < (W - 1) as f64 && w < (H - 1) as f64;
        if du < edge - 2.0 && dv < edge - 2.0 {
            assert!(!view.seen[v], "vertex {v} behind the occluder at ({u}, {w}) is seen");
        } else if (du > edge + 2.0 || dv > edge + 2.0) && inside_image {
            assert!(view.seen[v], "vertex {v} at ({u}, {w}) is not seen");
        }
        if !inside_image {
            assert!(!view.seen[v]);
        }
    }
    for v in front {
        let p = g.positions_m[v];
        let rim = p[0].abs() > 0.29 || p[1].abs() > 0.29;
        // The occluder's rim sits on a silhouette: its taps show the plane behind.
        assert_eq!(view.seen[v], !rim, "occluder vertex {v} at {p:?}");
    }
    // Every seen vertex's radiance is the linear image at its projection.
    for v in 0..g.vertex_count() {
        if view.seen[v] {
            let (u, w) = pixel(&cam, g.positions_m[v]);
            let want = linear(u, w);
            for c in 0..3 {
                assert!((view.radiance[v][c] - want[c]).abs() < 1e-5, "vertex {v}: {:?} against {want:?}", view.radiance[v]);
            }
        }
    }
    assert!((s.depth_at(100, 100) - 4.5).abs() < 1e-5, "{}", s.depth_at(100, 100));
    assert!((s.depth_at(10, 100) - 5.0).abs() < 1e-5, "{}", s.depth_at(10, 100));
    let eye = view.eye_m;
    assert!((eye[0]).abs() < 1e-12 && (eye[1]).abs() < 1e-12 && (eye[2] - 5.0).abs() < 1e-12, "{eye:?}");
}

#[test]
fn an_oblique_view_moves_the_shadow_of_the_occluder() {
    let (g, back, _) = two_planes();
    let eye = [2.0, 0.0, 4.0];
    let cam = camera(eye);
    let rgb = linear_image();
    let valid = vec![true; W * H];
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    let stats = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: None }).unwrap();
    assert_eq!(total(&stats), g.vertex_count());
    let view = s.view(0);
    // The ray from a back-plane point to the eye crosses z = 0.5 at p + (eye − p)/8:
    // hidden when that is well inside the occluder, seen when well outside.
    for v in back {
        let p = g.positions_m[v];
        let q = [p[0] + (eye[0] - p[0]) / 8.0, p[1] + (eye[1] - p[1]) / 8.0];
        let (u, w) = pixel(&cam, p);
        let inside_image = u > 1.0 && w > 1.0 && u < (W - 2) as f64 && w < (H - 2) as f64;
        if q[0].abs() < 0.27 && q[1].abs() < 0.27 {
            assert!(!view.seen[v], "{p:?} is seen through the occluder");
        } else if (q[0].abs() > 0.34 || q[1].abs() > 0.34) && inside_image {
            assert!(view.seen[v], "{p:?} at ({u}, {w}) is not seen");
        }
    }
}

#[test]
fn a_sphere_hides_its_back_and_its_limb() {
    let g = sphere(40, 80);
    let eye = [0.0, -6.0, 4.5];
    let cam = camera(eye);
    let rgb = linear_image();
    let valid = vec![true; W * H];
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    let stats = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: None }).unwrap();
    assert_eq!(total(&stats), g.vertex_count());
    assert_eq!(stats.outside, 0);
    assert!(stats.back_facing > g.vertex_count() / 3, "{stats:?}");
    let view = s.view(0);
    for v in 0..g.vertex_count() {
        let q = g.positions_m[v];
        let d = sub(eye, q);
        let cos = dot(q, d) / dot(d, d).sqrt();
        if cos < 0.1 {
            assert!(!view.seen[v], "vertex {v} with cos {cos} is seen");
        } else if cos > 0.3 {
            assert!(view.seen[v], "vertex {v} with cos {cos} is not seen ({stats:?})");
        }
    }
}

#[test]
fn invalid_pixels_mask_exactly_the_vertices_whose_taps_touch_them() {
    let (g, _, _) = two_planes();
    let cam = camera([0.0, 0.0, 5.0]);
    let rgb = linear_image();
    let all = vec![true; W * H];
    let mut masked = all.clone();
    let block = |x: usize, y: usize| (20..45).contains(&x) && (30..60).contains(&y);
    for (k, m) in masked.iter_mut().enumerate() {
        if block(k % W, k / W) {
            *m = false;
        }
    }
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &all, variance: None }).unwrap();
    let before = s.view(0).seen.to_vec();
    let stats = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &masked, variance: None }).unwrap();
    let after = s.view(0).seen;
    let mut lost = 0;
    for v in 0..g.vertex_count() {
        let (u, w) = pixel(&cam, g.positions_m[v]);
        let (i, j) = (u.floor() as usize, w.floor() as usize);
        let touches = before[v] && [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)].iter().any(|(x, y)| block(*x, *y));
        assert_eq!(after[v], before[v] && !touches, "vertex {v} at ({u}, {w})");
        lost += touches as usize;
    }
    assert!(lost > 10);
    assert_eq!(stats.invalid_pixels, lost);
    // A non-finite value in a valid pixel is refused the same way.
    let mut nan = rgb.clone();
    nan[100 * W + 10][1] = f32::NAN;
    let stats = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &nan, valid: &all, variance: None }).unwrap();
    assert!(stats.invalid_pixels >= 1 && stats.invalid_pixels <= 4, "{stats:?}");
}

#[test]
fn the_variance_of_a_bilinear_sample_is_the_weighted_sum_of_squares() {
    let (g, _, _) = two_planes();
    let cam = camera([0.0, 0.0, 5.0]);
    let rgb = linear_image();
    let valid = vec![true; W * H];
    let var = vec![2.0f32; W * H];
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: Some(&var) }).unwrap();
    let view = s.view(0);
    for v in 0..g.vertex_count() {
        if !view.seen[v] {
            assert!(s.variance()[v].is_infinite());
            continue;
        }
        let (u, w) = pixel(&cam, g.positions_m[v]);
        let (a, b) = (u - u.floor(), w - w.floor());
        let want = 2.0 * ((1.0 - a).powi(2) + a * a) * ((1.0 - b).powi(2) + b * b);
        assert!((s.variance()[v] - want).abs() < 1e-6, "{} against {want}", s.variance()[v]);
    }
}

#[test]
fn bad_input_is_refused_by_kind() {
    let (g, _, _) = two_planes();
    let cam = camera([0.0, 0.0, 5.0]);
    let rgb = linear_image();
    let valid = vec![true; W * H];
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    let e = s.sample(&g, &cam, &HdrImage { width: W - 1, height: H, rgb: &rgb, valid: &valid, variance: None }).unwrap_err();
    assert_eq!(e, SlfError::ImageSize { camera: (W, H), image: (W - 1, H) });
    let e = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb[1..], valid: &valid, variance: None }).unwrap_err();
    assert_eq!(e, SlfError::ImageLength { field: "rgb", expected: W * H, found: W * H - 1 });
    let e = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid[2..], variance: None }).unwrap_err();
    assert_eq!(e, SlfError::ImageLength { field: "valid", expected: W * H, found: W * H - 2 });
    let short = vec![1.0f32; 3];
    let e = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: Some(&short) }).unwrap_err();
    assert!(matches!(e, SlfError::ImageLength { field: "variance", .. }), "{e}");
    let image = HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: None };
    let mut bad = cam;
    bad.camera_from_object.translation_m[2] = f64::NAN;
    assert!(matches!(s.sample(&g, &bad, &image).unwrap_err(), SlfError::Transform(_)));
    let mut bad = cam;
    bad.camera_from_object.rotation[0][0] = f64::INFINITY;
    assert!(matches!(s.sample(&g, &bad, &image).unwrap_err(), SlfError::Transform(_)));
    let mut bad = cam;
    bad.camera_from_object.rotation[1] = [0.0, 0.0, 2.0];
    assert!(matches!(s.sample(&g, &bad, &image).unwrap_err(), SlfError::Transform(_)));
    let mut bad = cam;
    bad.camera_from_object.rotation[0] = bad.camera_from_object.rotation[0].map(|v| -v);
    assert!(matches!(s.sample(&g, &bad, &image).unwrap_err(), SlfError::Transform(_)), "a reflection is not a rotation");
    let mut bad = cam;
    bad.intrinsics.fx = 0.0;
    assert!(matches!(s.sample(&g, &bad, &image).unwrap_err(), SlfError::Intrinsics(_)));
    let mut bad = cam;
    bad.intrinsics.cy = f64::NAN;
    assert!(matches!(s.sample(&g, &bad, &image).unwrap_err(), SlfError::Intrinsics(_)));
    assert!(matches!(Sampler::new(SamplingConfig { depth_tolerance_rel: -1.0, ..Default::default() }).unwrap_err(), SlfError::Config(_)));
    assert!(matches!(Sampler::new(SamplingConfig { min_cos_view: f64::NAN, ..Default::default() }).unwrap_err(), SlfError::Config(_)));
}

#[test]
fn a_mesh_partly_behind_the_camera_is_neither_drawn_nor_seen_there() {
    let (g, _, _) = two_planes();
    // Inside the big plane's span, just above it: most of the plane is behind or far
    // to the side.
    let cam = PinholeCamera {
        intrinsics: Intrinsics { fx: 100.0, fy: 100.0, cx: 99.5, cy: 99.5, width: W, height: H },
        camera_from_object: RigidTransform::look_at([0.0, 0.0, 0.2], [0.0, 1.0, 0.2], [0.0, 0.0, 1.0]).unwrap(),
    };
    let rgb = linear_image();
    let valid = vec![true; W * H];
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    let stats = s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: None }).unwrap();
    assert_eq!(total(&stats), g.vertex_count());
    assert!(stats.outside > g.vertex_count() / 3, "{stats:?}");
    assert!(s.view(0).radiance.iter().all(|r| r.iter().all(|c| c.is_finite())));
}

/// A UV sphere of radius 1 (`rings + 1` rows of `segs` vertices, poles repeated).
fn sphere(rings: usize, segs: usize) -> SurfaceGeometry {
    let (mut p, mut t) = (vec![], vec![]);
    for i in 0..=rings {
        let th = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segs {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / segs as f64;
            p.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
        }
    }
    for i in 0..rings {
        for j in 0..segs {
            let at = |i: usize, j: usize| (i * segs + j % segs) as u32;
            t.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            t.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    let n = p.clone();
    SurfaceGeometry::new(p, &n, t).unwrap()
}

/// The WLS field spreads its vertices over threads on a mesh this size: every vertex
/// must still get its own samples (the fit of a lone point fed the same samples).
#[test]
fn sampled_views_train_each_vertex_of_a_large_mesh_as_a_lone_fit_would() {
    use crate::surface::{PointModelConfig, SurfaceLightField, SvdField, SvdFieldConfig, WlsField};
    use crate::wls::{centres, Basis, Layout, PointFit, PointFitConfig};
    let g = sphere(60, 100);
    assert!(g.vertex_count() > 6000);
    let layout = Layout::ConcentricDisk { rings: 4 };
    let config = PointFitConfig { basis: Basis::Linear, support: 2.0 * layout.spacing(), centres: centres(layout).unwrap() };
    let mut field = WlsField::new(g.clone(), PointModelConfig::Centres(config.clone())).unwrap();
    let mut svd = SvdField::new(g.clone(), SvdFieldConfig::default()).unwrap();
    let rgb = linear_image();
    let valid = vec![true; W * H];
    let mut s = Sampler::new(SamplingConfig::default()).unwrap();
    let probes = [1, g.vertex_count() / 2 + 7, g.vertex_count() - 150];
    let mut lone: Vec<PointFit> = probes.iter().map(|_| PointFit::new(config.clone()).unwrap()).collect();
    let eyes: Vec<[f64; 3]> = (0..12).map(|k| {
        let a = k as f64 * 0.9;
        [6.0 * a.cos(), 6.0 * a.sin(), 4.5 - 0.7 * k as f64]
    }).collect();
    for (k, eye) in eyes.iter().enumerate() {
        let up = [0.0, 0.0, 1.0];
        let cam = PinholeCamera { camera_from_object: RigidTransform::look_at(*eye, [0.0; 3], up).unwrap(), ..camera([0.0, 0.0, 5.0]) };
        s.sample(&g, &cam, &HdrImage { width: W, height: H, rgb: &rgb, valid: &valid, variance: None }).unwrap();
        let view = s.view(k);
        field.incorporate(&view).unwrap();
        svd.incorporate(&view).unwrap();
        for (fit, v) in lone.iter_mut().zip(probes) {
            if view.seen[v] {
                let dir = g.frames[v].view_direction(g.positions_m[v], view.eye_m).unwrap();
                fit.add(dir, view.radiance[v], 1.0).unwrap();
            }
        }
    }
    field.finish().unwrap();
    svd.finish().unwrap();
    let mut compared = 0;
    for (fit, v) in lone.iter_mut().zip(probes) {
        for eye in &eyes {
            let dir = g.frames[v].view_direction(g.positions_m[v], *eye).unwrap();
            if dir[2] < 0.0 {
                continue;
            }
            let (a, b) = (fit.eval(dir), field.radiance(v, *eye));
            assert_eq!(a, b, "vertex {v} toward {eye:?}");
            compared += a.is_some() as usize;
        }
    }
    assert!(compared > 5, "{compared}");
}
