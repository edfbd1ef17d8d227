//! Round trips through the writers: load(write(m)) == m, with the two stated
//! differences: normals are renormalised on load (an ulp at most, checked to 1e-15),
//! and OBJ renumbers attributed meshes by first use.

use super::builtin::{default_object, torus, uv_sphere};
use super::geometry::Mesh;
use super::obj::parse_obj;
use super::ply::parse_ply;
use super::ply_write::{write_ply, PlyEncoding};
use super::save::{save_mesh, MeshFormat};
use super::test_fixtures::cube_reference;
use super::{load_mesh, write_obj};

/// `m` with its vertices renumbered in order of first use by the triangles and unused
/// ones dropped: what obj.rs's weld gives back for a mesh with UVs or normals.
fn first_use_order(m: &Mesh) -> Mesh {
    let mut new_of = vec![u32::MAX; m.positions_m.len()];
    let mut out = Mesh { normals: m.normals.as_ref().map(|_| Vec::new()), uvs: m.uvs.as_ref().map(|_| Vec::new()), ..Default::default() };
    for tri in &m.triangles {
        let mut t = [0u32; 3];
        for (k, &i) in tri.iter().enumerate() {
            let i = i as usize;
            if new_of[i] == u32::MAX {
                new_of[i] = out.positions_m.len() as u32;
                out.positions_m.push(m.positions_m[i]);
                if let (Some(o), Some(s)) = (out.normals.as_mut(), m.normals.as_ref()) {
                    o.push(s[i]);
                }
                if let (Some(o), Some(s)) = (out.uvs.as_mut(), m.uvs.as_ref()) {
                    o.push(s[i]);
                }
            }
            t[k] = new_of[i];
        }
        out.triangles.push(t);
    }
    out
}

/// Equal, except normals to 1e-15 per component.
fn assert_same(got: &Mesh, want: &Mesh) {
    assert_eq!(got.positions_m, want.positions_m, "positions");
    assert_eq!(got.uvs, want.uvs, "uvs");
    assert_eq!(got.triangles, want.triangles, "triangles");
    match (&got.normals, &want.normals) {
        (None, None) => {}
        (Some(g), Some(w)) => {
            assert_eq!(g.len(), w.len());
            for (i, (a, b)) in g.iter().zip(w).enumerate() {
                assert!((0..3).all(|k| (a[k] - b[k]).abs() <= 1e-15), "normal {i}: {a:?} vs {b:?}");
            }
        }
        other => panic!("normals present on one side only: {:?}", other.0.is_some()),
    }
}

fn meshes() -> Vec<(&'static str, Mesh)> {
    let mut odd = uv_sphere(0.03, 8, 5);
    // Values whose shortest decimal form is long, and a negative zero.
    odd.positions_m[0] = [0.1 + 0.2, -1.0 / 3.0, -0.0];
    vec![("cube", cube_reference()), ("sphere", odd), ("torus", torus(0.05, 0.02, 12, 8)), ("default", default_object())]
}

#[test]
fn ply_ascii_and_binary_round_trip_every_attribute_in_vertex_order() {
    for (name, m) in meshes() {
        for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
            let bytes = write_ply(&m, enc, "round trip\nsecond line");
            let back = parse_ply(&bytes, name).unwrap_or_else(|e| panic!("{name} {enc:?}: {e}"));
            assert!(back.notes.is_empty(), "{:?}", back.notes);
            assert_same(&back.mesh, &m);
        }
    }
}

#[test]
fn obj_round_trips_positions_only_exactly_and_attributed_meshes_by_first_use() {
    for (name, m) in meshes() {
        let text = write_obj(&m, "written by the test");
        let back = parse_obj(&text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let want = if m.normals.is_none() && m.uvs.is_none() { m.clone() } else { first_use_order(&m) };
        assert_same(&back.mesh, &want);
        // Same surface: same corner positions triangle by triangle.
        for (t, _) in m.triangles.iter().enumerate() {
            assert_eq!(back.mesh.corners_m(t), m.corners_m(t), "{name} triangle {t}");
        }
    }
}

#[test]
fn a_mesh_in_first_use_order_round_trips_through_obj_exactly() {
    let m = first_use_order(&uv_sphere(0.02, 6, 4));
    let back = parse_obj(&write_obj(&m, ""), "s.obj").unwrap().mesh;
    assert_same(&back, &m);
    assert_eq!(back.triangles.len(), m.triangles.len());
}

#[test]
fn saved_files_load_back_through_the_extension_dispatch() {
    let dir = tempfile::tempdir().unwrap();
    let m = torus(0.05, 0.02, 10, 6);
    for (file, format) in [
        ("t.obj", MeshFormat::Obj),
        ("t.ply", MeshFormat::Ply(PlyEncoding::Ascii)),
        ("tb.ply", MeshFormat::Ply(PlyEncoding::BinaryLittleEndian)),
    ] {
        let path = dir.path().join(file);
        let bytes = save_mesh(&path, &m, format, "").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
        assert!(!dir.path().join(format!("{file}.partial")).exists());
        let back = load_mesh(&path).unwrap().mesh;
        let want = if format == MeshFormat::Obj { first_use_order(&m) } else { m.clone() };
        assert_same(&back, &want);
    }
    let e = save_mesh(&dir.path().join("missing/x.obj"), &m, MeshFormat::Obj, "").unwrap_err();
    assert!(e.to_string().contains("x.obj"), "{e}");
}
