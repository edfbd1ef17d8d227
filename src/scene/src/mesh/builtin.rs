//! Built-in objects for tests and the demo dry run: closed, outward-wound, with UVs and
//! normals. UV seams and poles are vertices duplicated at bit-identical positions
//! (computed from the wrapped grid index, never from 2π, whose sine is not 0), so the
//! position-welded topology is watertight.

use super::geometry::{normalized, Mesh};
use super::validate::repair;
use std::f64::consts::PI;

/// Grid of (rows+1) × (cols+1) vertices; vertex (i, j) is `i * (cols+1) + j`.
fn grid_index(cols: u32, i: u32, j: u32) -> u32 {
    i * (cols + 1) + j
}

/// Two triangles per cell, wound (i,j) → (i+1,j) → (i+1,j+1); `skip` drops a
/// triangle that would be degenerate at a pole.
fn grid_triangles(rows: u32, cols: u32, skip: impl Fn(u32, u32, bool) -> bool) -> Vec<[u32; 3]> {
    let mut out = Vec::with_capacity((rows * cols * 2) as usize);
    for i in 0..rows {
        for j in 0..cols {
            let (a, b, c, d) = (
                grid_index(cols, i, j),
                grid_index(cols, i + 1, j),
                grid_index(cols, i + 1, j + 1),
                grid_index(cols, i, j + 1),
            );
            if !skip(i, j, true) {
                out.push([a, b, c]);
            }
            if !skip(i, j, false) {
                out.push([a, c, d]);
            }
        }
    }
    out
}

/// Unit direction at ring `i` of `rings` (from +z down) and segment `j` of `segments`.
fn sphere_direction(i: u32, j: u32, rings: u32, segments: u32) -> [f64; 3] {
    if i == 0 {
        return [0.0, 0.0, 1.0];
    }
    if i == rings {
        return [0.0, 0.0, -1.0];
    }
    let theta = PI * i as f64 / rings as f64;
    let phi = 2.0 * PI * (j % segments) as f64 / segments as f64;
    [theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()]
}

/// A sphere of radius `radius_m` displaced along each direction by `radius_of(dir)`.
/// At least 3 segments and 2 rings (fewer are raised to that, not refused: a built-in
/// must always be a valid closed mesh).
fn displaced_sphere(segments: u32, rings: u32, radius_of: impl Fn([f64; 3]) -> f64) -> Mesh {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let mut mesh = Mesh::default();
    let mut uvs = Vec::new();
    for i in 0..=rings {
        for j in 0..=segments {
            let d = sphere_direction(i, j, rings, segments);
            let r = radius_of(d);
            mesh.positions_m.push([d[0] * r, d[1] * r, d[2] * r]);
            uvs.push([j as f64 / segments as f64, 1.0 - i as f64 / rings as f64]);
        }
    }
    mesh.uvs = Some(uvs);
    // The first triangle of a top cell and the second of a bottom cell have two pole corners.
    mesh.triangles = grid_triangles(rings, segments, |i, _, first| (i == 0 && !first) || (i == rings - 1 && first));
    finish(mesh)
}

/// Normals from the surface, and the grid's unused pole and seam copies dropped.
fn finish(mut mesh: Mesh) -> Mesh {
    mesh.normals = Some(mesh.vertex_normals_area_weighted());
    repair(mesh).0
}

/// A UV sphere centred on the origin; u runs with longitude, v from the south pole (0)
/// to the north (1).
pub fn uv_sphere(radius_m: f64, segments: u32, rings: u32) -> Mesh {
    let mut m = displaced_sphere(segments, rings, |_| radius_m);
    // Exact normals: the sphere's own rather than the faceted average.
    m.normals = Some(m.positions_m.iter().map(|&p| normalized(p).unwrap_or([0.0, 0.0, 1.0])).collect());
    m
}

/// A torus around the z axis: `major_radius_m` to the tube's centre, `minor_radius_m`
/// of the tube; u runs around z, v around the tube.
pub fn torus(major_radius_m: f64, minor_radius_m: f64, segments_major: u32, segments_minor: u32) -> Mesh {
    let (nu, nv) = (segments_major.max(3), segments_minor.max(3));
    let mut mesh = Mesh::default();
    let (mut uvs, mut normals) = (Vec::new(), Vec::new());
    for i in 0..=nu {
        let phi = 2.0 * PI * (i % nu) as f64 / nu as f64;
        for j in 0..=nv {
            let psi = 2.0 * PI * (j % nv) as f64 / nv as f64;
            let ring = major_radius_m + minor_radius_m * psi.cos();
            mesh.positions_m.push([ring * phi.cos(), ring * phi.sin(), minor_radius_m * psi.sin()]);
            normals.push([psi.cos() * phi.cos(), psi.cos() * phi.sin(), psi.sin()]);
            uvs.push([i as f64 / nu as f64, j as f64 / nv as f64]);
        }
    }
    mesh.uvs = Some(uvs);
    mesh.normals = Some(normals);
    // Every grid vertex is used (the seam copies too), so nothing needs dropping.
    mesh.triangles = grid_triangles(nu, nv, |_, _, _| false);
    mesh
}

/// The demo's object when no mesh is given: a 40 mm sphere with a smooth bumpy
/// displacement (±8 %), so view-dependent shading varies across the surface, and
/// 9 024 triangles with UVs: enough to exercise triangle rings, small enough for a
/// dry run.
pub fn default_object() -> Mesh {
    const RADIUS_M: f64 = 0.04;
    displaced_sphere(96, 48, |d| {
        // Zero at the poles and a function of the direction only, so seam and pole
        // copies land on identical positions.
        let bump = (5.0 * d[0]).sin() * (5.0 * d[1]).sin() * (5.0 * d[2]).sin() + 0.3 * (7.0 * d[2]).sin() * d[0];
        RADIUS_M * (1.0 + 0.08 * bump / 1.3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{validate, MeshRequirements};

    fn check_closed(m: &Mesh) {
        assert!(m.is_closed_manifold(), "not a closed oriented 2-manifold");
        assert!(m.edge_faces().values().all(|f| f.len() == 2));
        assert!(m.signed_volume_m3() > 0.0, "normals point inward");
        let r = validate(m, &MeshRequirements { needs_uvs: true, allow_non_manifold: false }).unwrap();
        assert!(r.is_clean(), "{:?}", r.lines());
        let n = m.normals.as_ref().unwrap();
        assert_eq!(n.len(), m.positions_m.len());
        // Vertex normals agree with the faces around them (outward, not flipped).
        let faces = m.triangle_normals();
        for (t, tri) in m.triangles.iter().enumerate() {
            let f = faces[t].unwrap();
            for &i in tri {
                assert!(crate::mesh::geometry::dot(f, n[i as usize]) > 0.0, "triangle {t} vertex {i}");
            }
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b
    }

    #[test]
    fn the_uv_sphere_is_closed_outward_and_has_the_right_area() {
        let m = uv_sphere(0.05, 64, 32);
        check_closed(&m);
        assert_eq!(m.triangles.len(), 64 * 30 * 2 + 2 * 64);
        assert!(rel(m.surface_area_m2(), 4.0 * PI * 0.05f64.powi(2)) < 0.01);
        assert!(rel(m.signed_volume_m3(), 4.0 / 3.0 * PI * 0.05f64.powi(3)) < 0.02);
        let tiny = uv_sphere(1.0, 0, 0); // raised to 3 × 2: a closed triangular bipyramid
        check_closed(&tiny);
        assert_eq!(tiny.triangles.len(), 6);
    }

    #[test]
    fn the_torus_is_closed_outward_and_has_the_right_area() {
        let m = torus(0.05, 0.02, 64, 32);
        check_closed(&m);
        assert!(rel(m.surface_area_m2(), 4.0 * PI * PI * 0.05 * 0.02) < 0.01);
        assert!(rel(m.signed_volume_m3(), 2.0 * PI * PI * 0.05 * 0.02f64.powi(2)) < 0.02);
    }

    #[test]
    fn the_default_object_is_closed_with_uvs_and_a_few_thousand_triangles() {
        let m = default_object();
        check_closed(&m);
        assert!((2000..=10000).contains(&m.triangles.len()), "{}", m.triangles.len());
        let b = m.bounding_box().unwrap();
        assert!(b.diagonal_m() > 0.1 && b.diagonal_m() < 0.16, "{b:?}");
        // It is bumpy: radii spread by more than a few percent.
        let radii: Vec<f64> = m.positions_m.iter().map(|&p| crate::mesh::geometry::norm(p)).collect();
        let (lo, hi) = radii.iter().fold((f64::MAX, 0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
        assert!(hi / lo > 1.05, "{lo} {hi}");
        assert_eq!(m.content_hash(), default_object().content_hash(), "deterministic");
    }
}
