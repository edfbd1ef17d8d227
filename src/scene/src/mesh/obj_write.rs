//! Wavefront OBJ writer: the inverse of obj.rs for every `Mesh`.
//!
//! Each mesh vertex `i` is written as one `v` (and one `vt`, `vn` when the mesh has
//! them) and every corner as `i/i/i` (1-based), so the loader's weld by (v, vt, vn)
//! keeps seam copies apart and gives back the same triangles. Numbers are written
//! with Rust's shortest round-trip formatting, so positions and UVs read back bit for
//! bit; the loader normalises normals again, which may move a unit normal by an ulp.
//!
//! One difference is structural: a mesh with UVs or normals is read back with its
//! vertices in order of first use by the triangles (obj.rs's weld) and without
//! unreferenced vertices; a positions-only mesh keeps its order exactly.

use super::geometry::Mesh;
use std::fmt::Write;

/// The OBJ text of a mesh. `comment` (one line per `\n`) heads the file after `#`.
pub fn write_obj(mesh: &Mesh, comment: &str) -> String {
    let mut s = String::with_capacity(64 * mesh.positions_m.len() + 32 * mesh.triangles.len());
    for line in comment.lines() {
        // Writing to a String cannot fail.
        let _ = writeln!(s, "# {line}");
    }
    for p in &mesh.positions_m {
        let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
    }
    for t in mesh.uvs.iter().flatten() {
        let _ = writeln!(s, "vt {} {}", t[0], t[1]);
    }
    for n in mesh.normals.iter().flatten() {
        let _ = writeln!(s, "vn {} {} {}", n[0], n[1], n[2]);
    }
    let (uv, n) = (mesh.uvs.is_some(), mesh.normals.is_some());
    for tri in &mesh.triangles {
        s.push('f');
        for &i in tri {
            let i = i as u64 + 1;
            let _ = match (uv, n) {
                (false, false) => write!(s, " {i}"),
                (true, false) => write!(s, " {i}/{i}"),
                (false, true) => write!(s, " {i}//{i}"),
                (true, true) => write!(s, " {i}/{i}/{i}"),
            };
        }
        s.push('\n');
    }
    s
}
