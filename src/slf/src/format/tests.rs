use super::*;
use crate::surface::{file_quality, hemisphere_directions, PointModelConfig, PositionedField, QualityConfig, QualityTracker, SlfError, SurfaceLightField, SvdField, SvdFieldConfig, WlsField};
use crate::test_scene::{eyes, sphere, train};
use crate::wls::{centres, AdaptiveConfig, Basis, Layout, PointFitConfig};
use std::path::Path;

fn wls_config() -> PointModelConfig {
    let layout = Layout::ConcentricDisk { rings: 3 };
    PointModelConfig::Centres(PointFitConfig { basis: Basis::Linear, support: 2.0 * layout.spacing(), centres: centres(layout).unwrap() })
}

fn positioned<F: SurfaceLightField + 'static>(make: impl Fn() -> Result<F, SlfError> + Send + 'static) -> PositionedField<F> {
    let g = sphere(10, 14);
    let mut field = PositionedField::new(make);
    for (position, phase) in [("front", 0.0), ("side", 0.9)] {
        for (image, eye) in eyes(40, phase).iter().enumerate() {
            let (radiance, seen) = crate::test_scene::view_samples(&g, *eye);
            field.incorporate(position, &crate::surface::VertexView { image, eye_m: *eye, radiance: &radiance, seen: &seen }).unwrap();
        }
    }
    field.finish().unwrap();
    field
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir).unwrap().flatten().map(|e| (e.file_name().to_string_lossy().to_string(), std::fs::read(e.path()).unwrap())).collect();
    out.sort();
    out
}

/// Written, read back equal, written again to the same bytes; and the file evaluates as
/// the live field does (to f32).
fn round_trip<F: SurfaceLightField + 'static>(mut field: PositionedField<F>) {
    let snapshot = field.snapshot().unwrap().unwrap();
    assert_eq!(snapshot.parts.len(), 2);
    assert_eq!(snapshot.images, 80);
    let a = tempfile::tempdir().unwrap();
    write_snapshot(a.path(), &snapshot).unwrap();
    let back = read_snapshot(a.path()).unwrap();
    assert!(back == snapshot, "the snapshot read back differs from the one written");
    let b = tempfile::tempdir().unwrap();
    write_snapshot(b.path(), &back).unwrap();
    assert_eq!(files(a.path()), files(b.path()), "a re-written snapshot differs byte for byte");

    let (mut compared, mut worst) = (0, 0.0f64);
    for eye in eyes(6, 0.4) {
        for v in 0..back.vertex_count() {
            let (Some(live), Some(file)) = (field.radiance(v, eye), back.radiance(v, eye)) else {
                assert_eq!(field.radiance(v, eye).is_some(), back.radiance(v, eye).is_some(), "vertex {v}: data in one and not the other");
                continue;
            };
            compared += 1;
            for c in 0..3 {
                worst = worst.max((live[c] - file[c]).abs() / (1e-3 + live[c].abs()));
            }
        }
    }
    assert!(compared > 100, "only {compared} samples compared");
    assert!(worst < 1e-4, "the file evaluates {worst} away from the live field");
}

#[test]
fn a_wls_slf_round_trips_bit_for_bit() {
    let g = sphere(10, 14);
    round_trip(positioned(move || WlsField::new(g.clone(), wls_config())));
}

#[test]
fn an_svd_slf_round_trips_bit_for_bit() {
    let g = sphere(10, 14);
    round_trip(positioned(move || SvdField::new(g.clone(), SvdFieldConfig::default())));
}

#[test]
fn a_new_snapshot_replaces_the_old_and_keeps_unchanged_atlases() {
    let g = sphere(8, 10);
    let mut field = WlsField::new(g.clone(), wls_config()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let views = eyes(30, 0.0);
    let snap = |field: &mut WlsField, sequence: u64| SlfSnapshot {
        sequence,
        images: sequence,
        geometry: field.geometry().snapshot(),
        parts: vec![PartSnapshot { camera_position: "a".into(), model: field.snapshot_model().unwrap() }],
    };
    train(&mut field, &g, &views[..10]);
    write_snapshot(dir.path(), &snap(&mut field, 1)).unwrap();
    let first = files(dir.path());
    train(&mut field, &g, &views[10..]);
    write_snapshot(dir.path(), &snap(&mut field, 2)).unwrap();
    let second = files(dir.path());
    assert_eq!(read_snapshot(dir.path()).unwrap().sequence, 2);
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    let (n1, n2) = (names(&first), names(&second));
    assert_eq!(n2.len(), n1.len(), "old atlases left behind: {n1:?} → {n2:?}");
    assert!(n2.iter().any(|n| n.starts_with("vertices-") && n1.contains(n)), "the unchanged geometry was renamed");
    assert!(n2.iter().any(|n| n.starts_with("part0-wls-") && !n1.contains(n)), "the coefficients did not change");
}

#[test]
fn damaged_or_foreign_files_are_refused_with_the_reason() {
    let g = sphere(6, 8);
    let mut field = WlsField::new(g.clone(), wls_config()).unwrap();
    train(&mut field, &g, &eyes(12, 0.0));
    let snapshot = SlfSnapshot { sequence: 1, images: 12, geometry: g.snapshot(), parts: vec![PartSnapshot { camera_position: "a".into(), model: field.snapshot_model().unwrap() }] };
    let dir = tempfile::tempdir().unwrap();
    let description = write_snapshot(dir.path(), &snapshot).unwrap();
    let text = std::fs::read_to_string(&description).unwrap();

    // An atlas changed on disk.
    let atlas = files(dir.path()).into_iter().find(|(n, _)| n.starts_with("part0-wls-")).unwrap();
    let mut bytes = atlas.1.clone();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x55;
    std::fs::write(dir.path().join(&atlas.0), &bytes).unwrap();
    assert!(matches!(read_snapshot(dir.path()), Err(FormatError::Hash { .. })));
    std::fs::write(dir.path().join(&atlas.0), &atlas.1).unwrap();
    assert!(read_snapshot(dir.path()).is_ok());

    for (edit, want) in [
        (text.replace(&format!("\"format_version\": {FORMAT_VERSION}"), "\"format_version\": 7"), "format_version 7"),
        (text.replace("\"vilcap-slf\"", "\"other\""), "field `format`"),
        (text.replace("\"images\": 12", "\"images\": 12, \"colour\": 3"), "unknown field `colour`"),
        (text.replace("\"basis\": \"linear\"", "\"basis\": \"cubic\""), "parts[0].basis"),
    ] {
        std::fs::write(&description, &edit).unwrap();
        let err = read_snapshot(dir.path()).unwrap_err().to_string();
        assert!(err.contains(want) && err.contains("slf.json"), "{err}");
    }
    std::fs::remove_file(&description).unwrap();
    assert!(matches!(read_snapshot(dir.path()), Err(FormatError::Io { .. })));
}

/// Quadtree fields (hierarchical and adaptive) are written as `wls-cells` parts, read
/// back bit for bit, and the file renders what the live field renders (to f32).
#[test]
fn a_quadtree_field_round_trips_and_renders_as_the_live_field() {
    let g = sphere(8, 10);
    for split_tolerance_rel in [None, Some(0.02)] {
        let config = AdaptiveConfig { basis: Basis::Quadratic, max_depth: 2, support_over_half_diagonal: 1.5, split_tolerance_rel, min_samples: 8 };
        let mut field = WlsField::new(g.clone(), PointModelConfig::Quadtree(config)).unwrap();
        for (image, eye) in eyes(40, 0.3).iter().enumerate() {
            let (radiance, seen) = crate::test_scene::view_samples(&g, *eye);
            field.incorporate(&crate::surface::VertexView { image, eye_m: *eye, radiance: &radiance, seen: &seen }).unwrap();
        }
        let snapshot = SlfSnapshot { sequence: 3, images: 40, geometry: g.snapshot(), parts: vec![PartSnapshot { camera_position: "a".into(), model: field.snapshot_model().unwrap() }] };
        let ModelSnapshot::WlsCells(cells) = &snapshot.parts[0].model else { panic!("a quadtree field is written as cells") };
        assert!(cells.centres.len() > g.vertex_count(), "{split_tolerance_rel:?}: some vertices use more than their root cell");
        let dir = tempfile::tempdir().unwrap();
        write_snapshot(dir.path(), &snapshot).unwrap();
        let back = read_snapshot(dir.path()).unwrap();
        assert_eq!(back, snapshot, "{split_tolerance_rel:?}: read back bit for bit");
        let mut compared = 0;
        for eye in eyes(7, 1.1) {
            for v in 0..g.vertex_count() {
                let (live, file) = (field.radiance(v, eye), back.radiance(v, eye));
                assert_eq!(live.is_some(), file.is_some(), "vertex {v}: {live:?} vs {file:?}");
                if let (Some(a), Some(b)) = (live, file) {
                    for c in 0..3 {
                        assert!((a[c] - b[c]).abs() <= 1e-5 * a[c].abs().max(1e-3), "vertex {v}: {a:?} vs {b:?}");
                    }
                    compared += 1;
                }
            }
        }
        assert!(compared > 100, "{compared}");
    }
}

#[test]
fn a_cell_part_in_an_older_version_or_with_cells_out_of_range_is_refused() {
    let g = sphere(6, 8);
    let config = AdaptiveConfig { basis: Basis::Linear, max_depth: 1, support_over_half_diagonal: 1.5, split_tolerance_rel: None, min_samples: 6 };
    let mut field = WlsField::new(g.clone(), PointModelConfig::Quadtree(config)).unwrap();
    for (image, eye) in eyes(20, 0.0).iter().enumerate() {
        let (radiance, seen) = crate::test_scene::view_samples(&g, *eye);
        field.incorporate(&crate::surface::VertexView { image, eye_m: *eye, radiance: &radiance, seen: &seen }).unwrap();
    }
    let snapshot = SlfSnapshot { sequence: 1, images: 20, geometry: g.snapshot(), parts: vec![PartSnapshot { camera_position: "a".into(), model: field.snapshot_model().unwrap() }] };
    let dir = tempfile::tempdir().unwrap();
    write_snapshot(dir.path(), &snapshot).unwrap();
    let description = dir.path().join("slf.json");
    let text = std::fs::read_to_string(&description).unwrap();
    std::fs::write(&description, text.replace("\"format_version\": 3", "\"format_version\": 2")).unwrap();
    let err = read_snapshot(dir.path()).unwrap_err().to_string();
    assert!(err.contains("parts[0].representation") && err.contains("format_version 3"), "{err}");
    // A writer that lost track of its cells is stopped before anything is written.
    let mut broken = snapshot.clone();
    let ModelSnapshot::WlsCells(cells) = &mut broken.parts[0].model else { panic!() };
    cells.cell_count[0] = cells.centres.len() as u32 + 1;
    assert!(matches!(write_snapshot(tempfile::tempdir().unwrap().path(), &broken), Err(FormatError::Inconsistent(m)) if m.contains("run past")));
}

/// A field of two camera positions with a quality tracker each, as `SlfStream` keeps
/// them; its file quality (the worst over positions), with vertex 0 marked unknown.
fn field_with_quality() -> (SlfSnapshot, VertexQuality, Vec<QualityTracker>) {
    let g = sphere(10, 14);
    let g2 = g.clone();
    let mut field = PositionedField::new(move || WlsField::new(g2.clone(), wls_config()));
    let mut trackers = Vec::new();
    for (position, phase, count) in [("front", 0.0, 30), ("side", 0.9, 6)] {
        let mut tracker = QualityTracker::new(g.clone(), QualityConfig::default()).unwrap();
        for (image, eye) in eyes(count, phase).iter().enumerate() {
            let (radiance, seen) = crate::test_scene::view_samples(&g, *eye);
            let view = crate::surface::VertexView { image, eye_m: *eye, radiance: &radiance, seen: &seen };
            let mut part = field.part_mut(position);
            tracker.observe(&view, |v| part.as_mut().and_then(|f| f.radiance(v, *eye))).unwrap();
            field.incorporate(position, &view).unwrap();
        }
        trackers.push(tracker);
    }
    let mut quality = file_quality(&trackers).unwrap();
    quality.psi[0] = f32::NAN;
    quality.psi_p[0] = f32::NAN;
    quality.psi_h[0] = f32::NAN;
    (field.snapshot().unwrap().unwrap(), quality, trackers)
}

#[test]
fn the_file_quality_is_the_worst_over_positions_in_range() {
    assert_eq!(hemisphere_directions(QualityConfig::default().min_cos_view).len(), 95);
    let (snapshot, quality, trackers) = field_with_quality();
    let n = snapshot.vertex_count();
    assert_eq!(quality.vertex_count(), n);
    quality.check(n).unwrap();
    let parts: Vec<Vec<(f64, f64)>> = trackers.iter().map(|t| t.vertex_quality()).collect();
    let (mut seen, mut unseen) = (0, 0);
    for v in 1..n {
        let (p, h) = (parts[0][v].0.max(parts[1][v].0), parts[0][v].1.max(parts[1][v].1));
        assert_eq!((quality.psi_p[v], quality.psi_h[v]), (p as f32, h as f32), "vertex {v}");
        assert_eq!(quality.psi[v], (p * p + h * h).sqrt() as f32);
        assert!((0.0..=PSI_MAX as f32).contains(&quality.psi[v]));
        if p == 1.0 && h == 1.0 {
            unseen += 1;
        } else {
            seen += 1;
        }
    }
    assert!(seen > n / 4 && unseen > 0, "{seen} seen by both positions, {unseen} not");
    // More views, a better sampled hemisphere: the front's thirty against the side's six.
    let mean_h = |t: usize| parts[t].iter().map(|q| q.1).sum::<f64>() / n as f64;
    assert!(mean_h(0) < mean_h(1), "mean ψ̄_h: front {} against side {}", mean_h(0), mean_h(1));
}

#[test]
fn an_slf_with_quality_round_trips_bit_for_bit() {
    let (snapshot, quality, _) = field_with_quality();
    let a = tempfile::tempdir().unwrap();
    write_snapshot_with_quality(a.path(), &snapshot, Some(&quality)).unwrap();
    assert!(files(a.path()).iter().any(|(n, _)| n.starts_with("quality-") && n.ends_with(".exr")));
    let (back, back_quality) = read_snapshot_with_quality(a.path()).unwrap();
    assert!(back == snapshot, "the snapshot read back differs from the one written");
    let back_quality = back_quality.expect("the quality atlas was not read back");
    assert!(back_quality == quality, "the quality read back differs bit for bit");
    assert!(back_quality.psi[0].is_nan() && !back_quality.psi[1].is_nan());
    // The plain reader reads the same file.
    assert!(read_snapshot(a.path()).unwrap() == snapshot);
    let b = tempfile::tempdir().unwrap();
    write_snapshot_with_quality(b.path(), &back, Some(&back_quality)).unwrap();
    assert_eq!(files(a.path()), files(b.path()), "a re-written snapshot with quality differs byte for byte");

    // The next snapshot without quality leaves no quality atlas behind, and reads as none.
    write_snapshot(a.path(), &snapshot).unwrap();
    assert!(!files(a.path()).iter().any(|(n, _)| n.starts_with("quality-")));
    assert!(!std::fs::read_to_string(a.path().join(DESCRIPTION_FILE)).unwrap().contains("quality"));
    let (again, none) = read_snapshot_with_quality(a.path()).unwrap();
    assert!(again == snapshot && none.is_none());
}

#[test]
fn a_version_1_file_reads_without_quality_and_may_not_name_one() {
    let (snapshot, quality, _) = field_with_quality();
    let dir = tempfile::tempdir().unwrap();
    let description = write_snapshot(dir.path(), &snapshot).unwrap();
    let text = std::fs::read_to_string(&description).unwrap();
    let this_version = format!("\"format_version\": {FORMAT_VERSION}");
    assert!(text.contains(&this_version) && FORMAT_VERSION == 3);
    // What version 1 wrote: the same description (WLS parts only), version 1.
    std::fs::write(&description, text.replace(&this_version, "\"format_version\": 1")).unwrap();
    let (old, none) = read_snapshot_with_quality(dir.path()).unwrap();
    assert!(old == snapshot && none.is_none());

    write_snapshot_with_quality(dir.path(), &snapshot, Some(&quality)).unwrap();
    let text = std::fs::read_to_string(&description).unwrap();
    std::fs::write(&description, text.replace(&this_version, "\"format_version\": 1")).unwrap();
    let err = read_snapshot_with_quality(dir.path()).unwrap_err().to_string();
    assert!(err.contains("slf.json") && err.contains("field `quality`") && err.contains("format_version 2"), "{err}");
}

#[test]
fn a_damaged_or_mismatched_quality_atlas_is_refused_naming_the_file_and_field() {
    let (snapshot, quality, _) = field_with_quality();
    let n = snapshot.vertex_count();
    let dir = tempfile::tempdir().unwrap();
    let description = write_snapshot_with_quality(dir.path(), &snapshot, Some(&quality)).unwrap();
    let text = std::fs::read_to_string(&description).unwrap();
    let (name, bytes) = files(dir.path()).into_iter().find(|(n, _)| n.starts_with("quality-")).unwrap();

    // Changed on disk: its hash no longer matches.
    let mut damaged = bytes.clone();
    let last = damaged.len() - 1;
    damaged[last] ^= 0x55;
    std::fs::write(dir.path().join(&name), &damaged).unwrap();
    let err = read_snapshot_with_quality(dir.path()).unwrap_err();
    assert!(matches!(err, FormatError::Hash { .. }), "{err}");
    let err = err.to_string();
    assert!(err.contains(&name) && err.contains("field `quality`") && err.contains("hashes to"), "{err}");
    // The plain reader refuses it too: the whole file is checked.
    assert!(read_snapshot(dir.path()).is_err());
    std::fs::write(dir.path().join(&name), &bytes).unwrap();
    assert!(read_snapshot_with_quality(dir.path()).unwrap().1.unwrap() == quality);

    // Another atlas named as the quality atlas (another's channels), with its true hash.
    let d: serde_json::Value = serde_json::from_str(&text).unwrap();
    let vertices = d["vertices"].clone();
    let mut edited = d.clone();
    edited["quality"]["path"] = vertices["path"].clone();
    edited["quality"]["sha256"] = vertices["sha256"].clone();
    std::fs::write(&description, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
    let err = read_snapshot_with_quality(dir.path()).unwrap_err().to_string();
    let vertices_file = vertices["path"].as_str().unwrap();
    assert!(err.contains(vertices_file) && err.contains("field `quality`") && err.contains("psi"), "{err}");

    // Sized for another mesh.
    let mut edited = d.clone();
    edited["quality"]["elements"] = serde_json::json!(n + 1);
    std::fs::write(&description, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
    let err = read_snapshot_with_quality(dir.path()).unwrap_err().to_string();
    assert!(err.contains("slf.json") && err.contains("field `quality.elements`"), "{err}");

    // Well-formed, hashed, and wrong: a ψ out of range, then a ψ that is not its parts'.
    type Edit = Box<dyn Fn(&mut VertexQuality)>;
    let edits: [(Edit, &str); 2] = [(Box::new(|q| q.psi[3] = 5.0), "vertex 3: ψ = 5"), (Box::new(|q| std::mem::swap(&mut q.psi, &mut q.psi_h)), "is not √(ψ_p² + ψ_h²)")];
    for (edit, want) in edits {
        let mut bad = quality.clone();
        edit(&mut bad);
        let channels = ["psi", "psi_p", "psi_h"].iter().zip([&bad.psi, &bad.psi_p, &bad.psi_h]).map(|(c, v)| (c.to_string(), super::atlas::Samples::F32(v.clone()))).collect();
        let bytes = super::atlas::encode(&super::atlas::Atlas { elements: n, channels }).unwrap();
        let sha = format!("sha256:{}", hex::encode(<sha2::Sha256 as sha2::Digest>::digest(&bytes)));
        let bad_name = format!("quality-{}.exr", &sha[7..23]);
        std::fs::write(dir.path().join(&bad_name), &bytes).unwrap();
        let mut edited = d.clone();
        edited["quality"]["path"] = serde_json::json!(bad_name);
        edited["quality"]["sha256"] = serde_json::json!(sha);
        std::fs::write(&description, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
        let err = read_snapshot_with_quality(dir.path()).unwrap_err().to_string();
        assert!(err.contains(&bad_name) && err.contains("field `quality`") && err.contains(want), "{err}");
        // And the writer refuses to write it.
        let err = write_snapshot_with_quality(tempfile::tempdir().unwrap().path(), &snapshot, Some(&bad)).unwrap_err().to_string();
        assert!(err.contains("quality") && err.contains(want), "{err}");
    }
    // One value too few.
    let mut short = quality.clone();
    short.psi_h.pop();
    let err = write_snapshot_with_quality(dir.path(), &snapshot, Some(&short)).unwrap_err().to_string();
    assert!(err.contains("psi_h") && err.contains(&format!("{n} vertices")), "{err}");
}

/// ψ_h per hemisphere direction (version 3): stored with the quality atlas, read back
/// bit for bit, averaging to the stored ψ_h, and giving a ψ that depends on the view.
#[test]
fn the_file_keeps_psi_h_per_direction_so_a_viewer_sees_psi_toward_its_eye() {
    let (snapshot, quality, trackers) = field_with_quality();
    let n = snapshot.vertex_count();
    let d = quality.directional.as_ref().expect("file_quality stores ψ_h per direction");
    let k = d.directions.len();
    assert_eq!(k, hemisphere_directions(QualityConfig::default().min_cos_view).len());
    assert_eq!(d.psi_h.len(), n * k);
    let dir = tempfile::tempdir().unwrap();
    write_snapshot_with_quality(dir.path(), &snapshot, Some(&quality)).unwrap();
    let (_, back) = read_snapshot_with_quality(dir.path()).unwrap();
    assert!(back.as_ref() == Some(&quality), "read back bit for bit, directions included");

    // One position alone: the mean over directions is the stored ψ_h.
    let one = file_quality(&trackers[..1]).unwrap();
    let od = one.directional.as_ref().unwrap();
    for v in 0..n {
        let mean = od.psi_h[v * k..][..k].iter().map(|h| *h as f64).sum::<f64>() / k as f64;
        assert!((mean - one.psi_h[v] as f64).abs() < 1e-5, "vertex {v}: {mean} vs {}", one.psi_h[v]);
    }
    // Toward the directions it was seen from ψ is lower than toward those it was not.
    let (mut toward_seen, mut elsewhere) = (0.0, 0.0);
    for v in 0..n {
        let (lo, hi) = (0..k).map(|i| one.psi_toward(v, d.directions[i].map(|x| x as f64))).fold((f32::INFINITY, 0f32), |(lo, hi), p| (lo.min(p), hi.max(p)));
        toward_seen += lo as f64;
        elsewhere += hi as f64;
    }
    assert!(toward_seen < 0.5 * elsewhere, "{toward_seen} vs {elsewhere}");

    // Half of it, or in a version-2 description, is refused.
    let description = dir.path().join(DESCRIPTION_FILE);
    let text = std::fs::read_to_string(&description).unwrap();
    let mut edited: serde_json::Value = serde_json::from_str(&text).unwrap();
    edited.as_object_mut().unwrap().remove("quality_psi_h");
    std::fs::write(&description, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
    let err = read_snapshot_with_quality(dir.path()).unwrap_err().to_string();
    assert!(err.contains("quality_directions") && err.contains("together"), "{err}");
    std::fs::write(&description, text.replace(&format!("\"format_version\": {FORMAT_VERSION}"), "\"format_version\": 2")).unwrap();
    let err = read_snapshot_with_quality(dir.path()).unwrap_err().to_string();
    assert!(err.contains("quality_directions") && err.contains("format_version 3"), "{err}");
}
