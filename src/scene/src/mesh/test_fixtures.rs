//! The unit cube [0,1]³ written as OBJ, ascii PLY and binary PLY by code, so the loader
//! tests compare three encodings of one known mesh. Vertex `i` is at
//! (i & 1, i >> 1 & 1, i >> 2 & 1); quads wind counter-clockwise seen from outside.

use super::geometry::Mesh;

pub(crate) const CUBE_QUADS: [[u32; 4]; 6] =
    [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];

pub(crate) fn cube_positions() -> Vec<[f64; 3]> {
    (0..8u32).map(|i| [(i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64]).collect()
}

/// The cube as every loader should return it: fan-triangulated quads, in file order.
pub(crate) fn cube_reference() -> Mesh {
    let triangles = CUBE_QUADS.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    Mesh { positions_m: cube_positions(), normals: None, uvs: None, triangles }
}

pub(crate) fn cube_obj() -> String {
    let mut s = String::from("# unit cube\nmtllib cube.mtl\no cube\ng sides\nusemtl grey\ns off\n");
    for p in cube_positions() {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for q in CUBE_QUADS {
        s += &format!("f {} {} {} {}  # quad\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    }
    s
}

/// Header with an extra per-vertex colour and per-face flag, which the loader must
/// skip by their declared types.
fn cube_ply_header(format: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment written by the test\nelement vertex 8\n\
         property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
         element face 6\nproperty list uchar int vertex_indices\nproperty short flags\nend_header\n"
    )
}

pub(crate) fn cube_ply_ascii() -> String {
    let mut s = cube_ply_header("ascii");
    for p in cube_positions() {
        s += &format!("{} {} {} 200\n", p[0], p[1], p[2]);
    }
    for q in CUBE_QUADS {
        s += &format!("4 {} {} {} {} 7\n", q[0], q[1], q[2], q[3]);
    }
    s
}

pub(crate) fn cube_ply_binary_le() -> Vec<u8> {
    let mut b = cube_ply_header("binary_little_endian").into_bytes();
    for p in cube_positions() {
        for c in p {
            b.extend_from_slice(&(c as f32).to_le_bytes());
        }
        b.push(200);
    }
    for q in CUBE_QUADS {
        b.push(4);
        for i in q {
            b.extend_from_slice(&(i as i32).to_le_bytes());
        }
        b.extend_from_slice(&7i16.to_le_bytes());
    }
    b
}
