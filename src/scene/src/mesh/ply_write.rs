//! PLY writer, ascii or binary little-endian: the inverse of ply.rs.
//!
//! `element vertex` with `double` x y z (then nx ny nz, then u v when present) and
//! `element face` with `property list uchar uint vertex_indices`. Doubles keep
//! positions and UVs bit for bit (ascii uses Rust's shortest round-trip formatting);
//! the loader normalises normals again, which may move a unit normal by an ulp. The
//! vertex order is kept exactly, unreferenced vertices included.

use super::geometry::Mesh;
use std::fmt::Write;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    Ascii,
    BinaryLittleEndian,
}

fn header(mesh: &Mesh, encoding: PlyEncoding, comment: &str) -> String {
    let mut h = String::from("ply\n");
    h += match encoding {
        PlyEncoding::Ascii => "format ascii 1.0\n",
        PlyEncoding::BinaryLittleEndian => "format binary_little_endian 1.0\n",
    };
    for line in comment.lines() {
        let _ = writeln!(h, "comment {line}");
    }
    let _ = writeln!(h, "element vertex {}", mesh.positions_m.len());
    h += "property double x\nproperty double y\nproperty double z\n";
    if mesh.normals.is_some() {
        h += "property double nx\nproperty double ny\nproperty double nz\n";
    }
    if mesh.uvs.is_some() {
        h += "property double u\nproperty double v\n";
    }
    let _ = writeln!(h, "element face {}", mesh.triangles.len());
    h += "property list uchar uint vertex_indices\nend_header\n";
    h
}

/// The values of vertex `i` in header order. Attribute arrays shorter than the vertex
/// count (a mesh validation would refuse) are written as zeros rather than panicking.
fn vertex_row(mesh: &Mesh, i: usize) -> Vec<f64> {
    let mut row = mesh.positions_m[i].to_vec();
    if let Some(ns) = &mesh.normals {
        row.extend_from_slice(&ns.get(i).copied().unwrap_or([0.0; 3]));
    }
    if let Some(uvs) = &mesh.uvs {
        row.extend_from_slice(&uvs.get(i).copied().unwrap_or([0.0; 2]));
    }
    row
}

/// The PLY bytes of a mesh. `comment` lines go into the header as `comment` lines.
pub fn write_ply(mesh: &Mesh, encoding: PlyEncoding, comment: &str) -> Vec<u8> {
    let mut out = header(mesh, encoding, comment).into_bytes();
    match encoding {
        PlyEncoding::Ascii => {
            let mut s = String::new();
            for i in 0..mesh.positions_m.len() {
                let row: Vec<String> = vertex_row(mesh, i).iter().map(|v| v.to_string()).collect();
                let _ = writeln!(s, "{}", row.join(" "));
            }
            for t in &mesh.triangles {
                let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
            }
            out.extend_from_slice(s.as_bytes());
        }
        PlyEncoding::BinaryLittleEndian => {
            for i in 0..mesh.positions_m.len() {
                vertex_row(mesh, i).iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
            }
            for t in &mesh.triangles {
                out.push(3);
                t.iter().for_each(|i| out.extend_from_slice(&i.to_le_bytes()));
            }
        }
    }
    out
}
