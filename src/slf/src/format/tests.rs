use super::*;
use crate::surface::{PointModelConfig, PositionedField, SlfError, SurfaceLightField, SvdField, SvdFieldConfig, WlsField};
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
        (text.replace("\"format_version\": 1", "\"format_version\": 7"), "format_version 7"),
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

#[test]
fn a_quadtree_field_says_it_cannot_be_written_yet() {
    let g = sphere(6, 8);
    let config = AdaptiveConfig { basis: Basis::Linear, max_depth: 2, support_over_half_diagonal: 1.5, split_tolerance_rel: None, min_samples: 6 };
    let mut field = WlsField::new(g, PointModelConfig::Quadtree(config)).unwrap();
    assert!(matches!(field.snapshot_model(), Err(SlfError::Config(reason)) if reason.contains("quadtree")));
}
