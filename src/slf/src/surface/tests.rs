use super::*;
use crate::test_scene::{eyes, sphere, train, truth, view_samples};
use crate::wls::{centres, Basis, Layout, PointFitConfig};

/// √Σ(ŷ − y)² / √Σy² over the vertices each held-out eye sees well (away from the
/// silhouette, where training data exists around the direction).
fn heldout_error(field: &mut dyn SurfaceLightField, g: &SurfaceGeometry, views: &[[f64; 3]]) -> (f64, usize) {
    let (mut e2, mut y2, mut missing) = (0.0, 0.0, 0);
    for eye in views {
        for (v, (p, f)) in g.positions_m.iter().zip(&g.frames).enumerate() {
            if f.view_direction(*p, *eye).unwrap()[2] < 0.5 {
                continue;
            }
            let y = truth(*p, f.normal, *eye);
            let yhat = field.radiance(v, *eye).unwrap_or_else(|| {
                missing += 1;
                [0.0; 3]
            });
            for c in 0..3 {
                e2 += (yhat[c] - y[c]).powi(2);
                y2 += y[c] * y[c];
            }
        }
    }
    ((e2 / y2).sqrt(), missing)
}

fn wls_config() -> PointModelConfig {
    let layout = Layout::ConcentricDisk { rings: 4 };
    PointModelConfig::Centres(PointFitConfig { basis: Basis::Linear, support: 2.0 * layout.spacing(), centres: centres(layout).unwrap() })
}

#[test]
fn frames_are_orthonormal_and_right_handed() {
    for n in [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 2.0, -3.0], [1e-9, 0.0, -1.0], [0.3, -0.9, 0.1]] {
        let f = LocalFrame::from_normal(n).unwrap();
        let (t, b, z) = (f.tangent, f.bitangent, f.normal);
        for (a, bb, want) in [(t, t, 1.0), (b, b, 1.0), (z, z, 1.0), (t, b, 0.0), (t, z, 0.0), (b, z, 0.0)] {
            assert!((crate::test_scene::dot(a, bb) - want).abs() < 1e-12, "{n:?}");
        }
        let cross = [t[1] * b[2] - t[2] * b[1], t[2] * b[0] - t[0] * b[2], t[0] * b[1] - t[1] * b[0]];
        assert!((crate::test_scene::dot(cross, z) - 1.0).abs() < 1e-12, "{n:?} is left-handed");
    }
    assert!(LocalFrame::from_normal([0.0; 3]).is_none());
    assert!(LocalFrame::from_normal([f64::NAN, 0.0, 1.0]).is_none());
}

#[test]
fn ring_patches_cover_every_vertex_once() {
    let g = sphere(12, 16);
    let patches = ring_patches(&vertex_neighbours(g.vertex_count(), &g.triangles));
    let mut count = vec![0; g.vertex_count()];
    for p in &patches {
        assert!(p.len() >= 2, "a patch of one vertex: {p:?}");
        for v in p {
            count[*v as usize] += 1;
        }
    }
    assert!(count.iter().all(|c| *c == 1), "{count:?}");
    // Rings, not the whole mesh: patches are a few vertices each.
    assert!(patches.len() > g.vertex_count() / 10);
}

#[test]
fn both_representations_predict_held_out_views() {
    let g = sphere(28, 40);
    let training = eyes(120, 0.0);
    let heldout = eyes(15, 1.1);
    let mut wls = WlsField::new(g.clone(), wls_config()).unwrap();
    let mut svd = SvdField::new(g.clone(), SvdFieldConfig::default()).unwrap();
    for field in [&mut svd as &mut dyn SurfaceLightField, &mut wls] {
        train(field, &g, &training);
        let (error, missing) = heldout_error(field, &g, &heldout);
        eprintln!("{}: held-out error {error}", field.name());
        assert!(error < 0.03, "{}: held-out error {error}", field.name());
        assert_eq!(missing, 0, "{}", field.name());
    }
}

#[test]
fn a_field_with_few_views_is_worse_than_with_many() {
    // The error must respond to the data: a check that could fail.
    let g = sphere(10, 14);
    let heldout = eyes(10, 0.7);
    let mut errors = Vec::new();
    for n in [12, 120] {
        let mut wls = WlsField::new(g.clone(), wls_config()).unwrap();
        train(&mut wls, &g, &eyes(n, 0.0));
        errors.push(heldout_error(&mut wls, &g, &heldout).0);
    }
    assert!(errors[1] < 0.5 * errors[0], "{errors:?}");
}

#[test]
fn positioned_field_sums_its_positions() {
    let g = sphere(8, 10);
    let training = eyes(60, 0.0);
    let g2 = g.clone();
    let mut field = PositionedField::new(move || WlsField::new(g2.clone(), wls_config()));
    for (image, eye) in training.iter().enumerate() {
        let (radiance, seen) = view_samples(&g, *eye);
        let half: Vec<[f64; 3]> = radiance.iter().map(|r| r.map(|x| 0.5 * x)).collect();
        // The same light split evenly between two camera positions.
        for position in ["left", "right"] {
            field.incorporate(position, &VertexView { image, eye_m: *eye, radiance: &half, seen: &seen }).unwrap();
        }
    }
    field.finish().unwrap();
    assert_eq!(field.positions().collect::<Vec<_>>(), ["left", "right"]);
    let mut whole = WlsField::new(g.clone(), wls_config()).unwrap();
    train(&mut whole, &g, &training);
    let eye = eyes(5, 0.4)[2];
    for v in 0..g.vertex_count() {
        if let (Some(a), Some(b)) = (field.radiance(v, eye), whole.radiance(v, eye)) {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() < 1e-9 * (1.0 + b[c].abs()), "vertex {v}: {a:?} vs {b:?}");
            }
        }
    }
}

#[test]
fn bad_input_is_refused_with_its_reason() {
    let g = sphere(6, 8);
    let n = g.vertex_count();
    let mut wls = WlsField::new(g.clone(), wls_config()).unwrap();
    let short = vec![[0.0; 3]; n - 1];
    let seen = vec![true; n];
    let err = wls.incorporate(&VertexView { image: 3, eye_m: [0.0, 0.0, 5.0], radiance: &short, seen: &seen }).unwrap_err();
    assert_eq!(err, SlfError::ViewLength { image: 3, field: "radiance", expected: n, found: n - 1 });
    let radiance = vec![[f64::NAN; 3]; n];
    let err = wls.incorporate(&VertexView { image: 4, eye_m: [0.0, 0.0, 5.0], radiance: &radiance, seen: &seen }).unwrap_err();
    assert!(matches!(err, SlfError::Wls { image: 4, .. }), "{err}");
    let err = wls.incorporate(&VertexView { image: 5, eye_m: [f64::INFINITY, 0.0, 5.0], radiance: &vec![[0.0; 3]; n], seen: &seen }).unwrap_err();
    assert!(matches!(err, SlfError::Eye { image: 5, .. }));
    let err = SurfaceGeometry::new(vec![[0.0; 3]; 2], &[[0.0, 0.0, 1.0], [0.0; 3]], vec![]).unwrap_err();
    assert!(matches!(err, SlfError::Vertex { vertex: 1, .. }), "{err}");
    let err = SurfaceGeometry::new(vec![[0.0; 3]; 2], &[[0.0, 0.0, 1.0]; 2], vec![[0, 1, 2]]).unwrap_err();
    assert_eq!(err, SlfError::TriangleIndex { triangle: 0, vertex: 2, vertex_count: 2 });
}

#[test]
fn view_map_reproduces_a_linear_function() {
    let samples: Vec<([f64; 2], Vec<f64>)> = (0..60)
        .map(|i| {
            let t = i as f64 * 2.399;
            let r = ((i as f64 + 0.5) / 60.0).sqrt() * 0.95;
            let p = [r * t.cos(), r * t.sin()];
            (p, vec![1.0 + 2.0 * p[0] - p[1], -0.5 * p[1]])
        })
        .collect();
    let map = ViewMap::resample(&samples, 2, 24).unwrap();
    let mut out = [0.0; 2];
    for p in [[0.0, 0.0], [0.3, -0.4], [-0.5, 0.5]] {
        map.at_disk(p, &mut out);
        assert!((out[0] - (1.0 + 2.0 * p[0] - p[1])).abs() < 1e-9, "{p:?}: {out:?}");
        assert!((out[1] + 0.5 * p[1]).abs() < 1e-9, "{p:?}: {out:?}");
    }
}

/// Each image first scored against the field's prediction, then taken in.
fn train_with_quality(field: &mut WlsField, quality: &mut QualityTracker, g: &SurfaceGeometry, views: &[[f64; 3]]) {
    for (image, eye) in views.iter().enumerate() {
        let (radiance, seen) = view_samples(g, *eye);
        let view = VertexView { image, eye_m: *eye, radiance: &radiance, seen: &seen };
        quality.observe(&view, |v| field.radiance(v, *eye)).unwrap();
        field.incorporate(&view).unwrap();
    }
}

#[test]
fn the_quality_heuristic_points_at_the_side_not_yet_seen() {
    let g = sphere(12, 16);
    // Views from the +x half only.
    let seen_side: Vec<[f64; 3]> = eyes(80, 0.0).into_iter().filter(|e| e[0] > 0.5).collect();
    let mut field = WlsField::new(g.clone(), wls_config()).unwrap();
    let mut quality = QualityTracker::new(g.clone(), QualityConfig::default()).unwrap();
    train_with_quality(&mut field, &mut quality, &g, &seen_side);
    let (east, west) = ([6.0, 0.0, 2.0], [-6.0, 0.0, 2.0]);
    let (score_east, score_west) = (quality.view_score(east), quality.view_score(west));
    assert!(score_west > 2.0 * score_east, "unseen side {score_west} against seen side {score_east}");
    // A vertex facing east, seen often, is well sampled toward the east.
    let v = (0..g.vertex_count()).find(|v| g.positions_m[*v][0] > 0.95).unwrap();
    assert!(quality.psi(v, east).unwrap() < 0.5, "ψ {:?}", quality.psi(v, east));
    assert!(quality.psi(v, west).is_none(), "the vertex faces away from the west");
    let triangles = quality.triangle_psi(west);
    assert_eq!(triangles.len(), g.triangles.len());
    assert!(triangles.iter().any(|t| *t > 0.9));
    // What the file stores, without a view: the east-facing vertex's ψ̄_h is the mean of
    // its ψ_h over the hemisphere (below 1: part of it is sampled; most is not, so near
    // it), its ψ_p as tracked; a vertex facing west was never seen: (1, 1).
    let per_vertex = quality.vertex_quality();
    assert_eq!(per_vertex.len(), g.vertex_count());
    let (p, h) = per_vertex[v];
    assert!(p < 0.5 && h > 0.2 && h < 0.95, "east vertex (ψ_p, ψ̄_h) = ({p}, {h})");
    let west_vertex = (0..g.vertex_count()).find(|v| g.positions_m[*v][0] < -0.95).unwrap();
    assert_eq!(per_vertex[west_vertex], (1.0, 1.0));
    // ψ̄_h is the mean of the tracker's own ψ_h toward the hemisphere's directions.
    let frame = g.frames[v];
    let directions = super::hemisphere_directions(QualityConfig::default().min_cos_view);
    let mean: f64 = directions
        .iter()
        .map(|d| {
            let world: [f64; 3] = std::array::from_fn(|k| d[0] * frame.tangent[k] + d[1] * frame.bitangent[k] + d[2] * frame.normal[k]);
            let eye: [f64; 3] = std::array::from_fn(|k| g.positions_m[v][k] + 1e3 * world[k]);
            let psi = quality.psi(v, eye).unwrap();
            (psi * psi - p * p).max(0.0).sqrt()
        })
        .sum::<f64>()
        / directions.len() as f64;
    assert!((mean - h).abs() < 1e-3, "ψ̄_h {h} against the mean of ψ_h over the directions {mean}");
}

#[test]
fn the_innovation_falls_as_the_same_light_field_is_seen_again() {
    let g = sphere(10, 14);
    let views = eyes(40, 0.0);
    let mut field = WlsField::new(g.clone(), wls_config()).unwrap();
    let mut quality = QualityTracker::new(g.clone(), QualityConfig { reference_angle_rad: 1e-9, ..QualityConfig::default() }).unwrap();
    train_with_quality(&mut field, &mut quality, &g, &views);
    // With ψ_h saturated at 1 everywhere but on the sampled directions themselves,
    // ψ² − 1 is ψ_p²: a second pass over the same images is predicted well.
    let eye = views[20];
    let before: f64 = (0..g.vertex_count()).filter_map(|v| quality.psi(v, eye)).sum();
    train_with_quality(&mut field, &mut quality, &g, &views);
    let after: f64 = (0..g.vertex_count()).filter_map(|v| quality.psi(v, eye)).sum();
    assert!(after < before, "ψ toward a sampled direction: {before} → {after}");
    assert!(QualityTracker::new(g, QualityConfig { smoothing: 0.0, ..QualityConfig::default() }).is_err());
}
