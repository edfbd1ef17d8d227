//! Is a mesh fit for the surface-light-field core, and what would make it so.
//!
//! Faults fall in two kinds. Refused, because no automatic fix is right: a non-finite
//! value, an out-of-range index, an attribute array of the wrong length, missing UVs
//! where surface maps need them, a non-manifold edge (unless allowed), no triangles.
//! Repairable, because the fix loses nothing of the surface: degenerate and duplicate
//! triangles, unreferenced vertices. `validate` refuses the first kind and counts the
//! second; `repair` removes the second and lists every removal. Typical use:
//! `let (mesh, report) = repair(mesh); validate(&mesh, &req)?;`.

use super::error::MeshError;
use super::geometry::Mesh;
use std::collections::HashSet;

/// A triangle is degenerate when its area is below this times the squared bounding-box
/// diagonal (a sliver 10⁻⁶ of the object's size across, on a 1-diagonal base): zero
/// up to rounding, whatever the object's scale.
pub const DEGENERATE_AREA_REL: f64 = 1e-12;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MeshRequirements {
    /// Surface maps are parameterised by UV: the SLF core sets this.
    pub needs_uvs: bool,
    /// Accept edges in more than two triangles (reported, not refused). A preview may;
    /// the SLF core's triangle rings may not.
    pub allow_non_manifold: bool,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NonManifoldEdge {
    /// Position-class ids (see `Mesh::position_classes`), lower first.
    pub edge: [u32; 2],
    pub triangles: Vec<usize>,
}

/// What validation found or repair changed. Indices refer to the mesh given, not the
/// result.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshReport {
    pub vertices_in: usize,
    pub triangles_in: usize,
    pub vertices_out: usize,
    pub triangles_out: usize,
    /// Area below this (m²) counted as zero: `DEGENERATE_AREA_REL` × diagonal².
    pub degenerate_area_tolerance_m2: f64,
    /// A repeated corner index or an area below the tolerance.
    pub degenerate_triangles: Vec<usize>,
    /// The same three vertices as an earlier triangle, in any order; the first is kept.
    pub duplicate_triangles: Vec<usize>,
    pub unreferenced_vertices: Vec<usize>,
    pub non_manifold_edges: Vec<NonManifoldEdge>,
    /// Edges in one triangle only: the mesh is open there (allowed, reported).
    pub boundary_edges: usize,
    /// Why `repair` left the mesh untouched, if it did.
    pub not_repaired: Option<String>,
}

impl MeshReport {
    /// Nothing for repair to do.
    pub fn is_clean(&self) -> bool {
        self.degenerate_triangles.is_empty()
            && self.duplicate_triangles.is_empty()
            && self.unreferenced_vertices.is_empty()
    }

    /// One line per change or finding, for a person.
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let list = |v: &[usize]| {
            let head: Vec<String> = v.iter().take(8).map(|i| i.to_string()).collect();
            format!("{}{}", head.join(", "), if v.len() > 8 { ", …" } else { "" })
        };
        if !self.degenerate_triangles.is_empty() {
            out.push(format!(
                "{} degenerate triangle(s) (area < {:.3e} m² or a repeated corner): {}",
                self.degenerate_triangles.len(),
                self.degenerate_area_tolerance_m2,
                list(&self.degenerate_triangles)
            ));
        }
        if !self.duplicate_triangles.is_empty() {
            out.push(format!(
                "{} duplicate triangle(s): {}",
                self.duplicate_triangles.len(),
                list(&self.duplicate_triangles)
            ));
        }
        if !self.unreferenced_vertices.is_empty() {
            out.push(format!(
                "{} unreferenced vertex(es): {}",
                self.unreferenced_vertices.len(),
                list(&self.unreferenced_vertices)
            ));
        }
        for e in &self.non_manifold_edges {
            out.push(format!("non-manifold edge {:?} in triangles {:?}", e.edge, e.triangles));
        }
        if self.boundary_edges > 0 {
            out.push(format!("{} boundary edge(s): the surface is open", self.boundary_edges));
        }
        if let Some(r) = &self.not_repaired {
            out.push(format!("not repaired: {r}"));
        }
        out
    }
}

/// The faults no repair fixes, other than the topological ones; checked first so the
/// rest can index freely.
fn check_refusable(mesh: &Mesh) -> Result<(), MeshError> {
    let n = mesh.positions_m.len();
    if let Some(ns) = &mesh.normals {
        if ns.len() != n {
            return Err(MeshError::AttributeLength { attribute: "normals", len: ns.len(), vertex_count: n });
        }
    }
    if let Some(uvs) = &mesh.uvs {
        if uvs.len() != n {
            return Err(MeshError::AttributeLength { attribute: "uvs", len: uvs.len(), vertex_count: n });
        }
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&index) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(MeshError::IndexOutOfRange { triangle: t, index, vertex_count: n });
        }
    }
    let bad = |v: &[f64]| v.iter().any(|x| !x.is_finite());
    for (i, p) in mesh.positions_m.iter().enumerate() {
        if bad(p) {
            return Err(MeshError::NonFinite { vertex: i, attribute: "position", value: p.to_vec() });
        }
    }
    for (i, p) in mesh.normals.iter().flatten().enumerate() {
        if bad(p) {
            return Err(MeshError::NonFinite { vertex: i, attribute: "normal", value: p.to_vec() });
        }
    }
    for (i, p) in mesh.uvs.iter().flatten().enumerate() {
        if bad(p) {
            return Err(MeshError::NonFinite { vertex: i, attribute: "uv", value: p.to_vec() });
        }
    }
    Ok(())
}

/// What repair would remove, for a mesh that passed `check_refusable`.
fn find_repairable(mesh: &Mesh) -> MeshReport {
    let diag = mesh.bounding_box().map(|b| b.diagonal_m()).unwrap_or(0.0);
    let tol = DEGENERATE_AREA_REL * diag * diag;
    // Finite: `check_refusable` ran first.
    let areas = mesh.triangle_areas_m2();
    let mut report = MeshReport {
        vertices_in: mesh.positions_m.len(),
        triangles_in: mesh.triangles.len(),
        degenerate_area_tolerance_m2: tol,
        ..Default::default()
    };
    let mut seen: HashSet<[u32; 3]> = HashSet::new();
    let mut used = vec![false; mesh.positions_m.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || areas[t] < tol || areas[t] == 0.0 {
            report.degenerate_triangles.push(t);
            continue;
        }
        let mut key = *tri;
        key.sort_unstable();
        if !seen.insert(key) {
            report.duplicate_triangles.push(t);
            continue;
        }
        tri.iter().for_each(|&i| used[i as usize] = true);
    }
    report.unreferenced_vertices = (0..used.len()).filter(|&i| !used[i]).collect();
    report.vertices_out = report.vertices_in - report.unreferenced_vertices.len();
    report.triangles_out = report.triangles_in - report.degenerate_triangles.len() - report.duplicate_triangles.len();
    report
}

/// The mesh without what `report` lists, vertices renumbered in their old order.
fn apply(mesh: Mesh, report: &MeshReport) -> Mesh {
    let drop_t: HashSet<usize> =
        report.degenerate_triangles.iter().chain(&report.duplicate_triangles).copied().collect();
    let mut new_index = vec![u32::MAX; mesh.positions_m.len()];
    let mut next = 0u32;
    let unref: HashSet<usize> = report.unreferenced_vertices.iter().copied().collect();
    for (i, slot) in new_index.iter_mut().enumerate() {
        if !unref.contains(&i) {
            *slot = next;
            next += 1;
        }
    }
    let keep = |i: &usize| !unref.contains(i);
    let pick = |v: &Vec<[f64; 3]>| v.iter().enumerate().filter(|(i, _)| keep(i)).map(|(_, p)| *p).collect();
    Mesh {
        positions_m: pick(&mesh.positions_m),
        normals: mesh.normals.as_ref().map(pick),
        uvs: mesh.uvs.as_ref().map(|v| v.iter().enumerate().filter(|(i, _)| keep(i)).map(|(_, p)| *p).collect()),
        triangles: mesh
            .triangles
            .iter()
            .enumerate()
            .filter(|(t, _)| !drop_t.contains(t))
            .map(|(_, tri)| tri.map(|i| new_index[i as usize]))
            .collect(),
    }
}

/// Edges of the triangles that repair keeps: non-manifold ones, and the boundary count.
fn topology(mesh: &Mesh, report: &mut MeshReport) {
    let drop_t: HashSet<usize> =
        report.degenerate_triangles.iter().chain(&report.duplicate_triangles).copied().collect();
    let mut edges: Vec<_> = mesh
        .edge_faces()
        .into_iter()
        .map(|(e, ts)| (e, ts.into_iter().filter(|t| !drop_t.contains(t)).collect::<Vec<_>>()))
        .collect();
    edges.sort();
    report.boundary_edges = edges.iter().filter(|(_, ts)| ts.len() == 1).count();
    report.non_manifold_edges = edges
        .into_iter()
        .filter(|(_, ts)| ts.len() > 2)
        .map(|(edge, triangles)| NonManifoldEdge { edge, triangles })
        .collect();
}

/// Refuse what cannot be used or fixed; report what repair would remove.
pub fn validate(mesh: &Mesh, req: &MeshRequirements) -> Result<MeshReport, MeshError> {
    check_refusable(mesh)?;
    if req.needs_uvs && mesh.uvs.is_none() {
        return Err(MeshError::MissingUvs);
    }
    let mut report = find_repairable(mesh);
    if report.triangles_out == 0 {
        return Err(MeshError::Empty { after_repair: report.triangles_in > 0 });
    }
    topology(mesh, &mut report);
    if !req.allow_non_manifold {
        if let Some(e) = report.non_manifold_edges.first() {
            return Err(MeshError::NonManifoldEdge { edge: e.edge, triangles: e.triangles.clone() });
        }
    }
    Ok(report)
}

/// Remove degenerate and duplicate triangles and then unreferenced vertices; nothing
/// else changes. A mesh with a refusable fault comes back untouched, with the reason
/// in `not_repaired` (validate it to get the error).
pub fn repair(mesh: Mesh) -> (Mesh, MeshReport) {
    if let Err(e) = check_refusable(&mesh) {
        let n = (mesh.positions_m.len(), mesh.triangles.len());
        let report = MeshReport {
            vertices_in: n.0,
            triangles_in: n.1,
            vertices_out: n.0,
            triangles_out: n.1,
            not_repaired: Some(e.to_string()),
            ..Default::default()
        };
        return (mesh, report);
    }
    let mut report = find_repairable(&mesh);
    topology(&mesh, &mut report);
    let out = apply(mesh, &report);
    (out, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_fixtures::cube_reference;

    fn req() -> MeshRequirements {
        MeshRequirements::default()
    }

    #[test]
    fn a_clean_cube_passes_and_repair_changes_nothing() {
        let r = validate(&cube_reference(), &req()).unwrap();
        assert!(r.is_clean() && r.non_manifold_edges.is_empty() && r.boundary_edges == 0, "{:?}", r.lines());
        let (m, r) = repair(cube_reference());
        assert_eq!(m, cube_reference());
        assert!(r.lines().is_empty());
    }

    #[test]
    fn a_nan_vertex_is_refused_by_name() {
        let mut m = cube_reference();
        m.positions_m[5][1] = f64::NAN;
        let e = validate(&m, &req()).unwrap_err();
        assert!(matches!(e, MeshError::NonFinite { vertex: 5, attribute: "position", .. }), "{e}");
        assert!(e.to_string().starts_with("vertex 5: position"), "{e}");
        assert!(e.clone().in_file("c.obj").to_string().starts_with("c.obj: vertex 5"), "{e}");
        let (same, r) = repair(m.clone());
        assert_eq!(same.triangles, m.triangles);
        assert!(r.not_repaired.is_some());
    }

    #[test]
    fn an_out_of_range_index_is_refused_naming_the_triangle() {
        let mut m = cube_reference();
        m.triangles[3][2] = 8;
        let e = validate(&m, &req()).unwrap_err();
        assert_eq!(e, MeshError::IndexOutOfRange { triangle: 3, index: 8, vertex_count: 8 });
    }

    #[test]
    fn degenerate_duplicate_and_unreferenced_are_removed_and_only_they() {
        let mut m = cube_reference();
        m.positions_m.push([0.5, 0.5, 0.5]); // 8: unreferenced
        m.positions_m.push([0.5, 0.0, 0.0]); // 9: on the 0–1 edge: a zero-area triangle
        m.triangles.push([0, 9, 1]); // 12: zero area
        m.triangles.push([2, 2, 3]); // 13: repeated index
        m.triangles.push([3, 0, 2]); // 14: triangle 0 again, rotated
        let r = validate(&m, &req()).unwrap();
        assert_eq!(r.degenerate_triangles, vec![12, 13]);
        assert_eq!(r.duplicate_triangles, vec![14]);
        // 9 is used only by a removed triangle, so it goes too.
        assert_eq!(r.unreferenced_vertices, vec![8, 9]);
        let (fixed, rr) = repair(m);
        assert_eq!(rr, r);
        assert_eq!(fixed, cube_reference(), "exactly the reported ones were removed");
        assert_eq!((rr.vertices_out, rr.triangles_out), (8, 12));
        assert_eq!(rr.lines().len(), 3);
    }

    #[test]
    fn a_non_manifold_edge_is_refused_unless_allowed() {
        let mut m = cube_reference();
        m.positions_m.push([0.5, 0.5, 2.0]);
        m.triangles.push([4, 5, 8]); // edge 4–5 now in three triangles
        let e = validate(&m, &req()).unwrap_err();
        assert!(matches!(&e, MeshError::NonManifoldEdge { edge: [4, 5], triangles } if triangles.len() == 3), "{e}");
        let allow = MeshRequirements { allow_non_manifold: true, ..req() };
        let r = validate(&m, &allow).unwrap();
        assert_eq!(r.non_manifold_edges.len(), 1);
        assert_eq!(r.boundary_edges, 2);
        assert!(r.lines().iter().any(|l| l.contains("non-manifold edge [4, 5]")));
    }

    #[test]
    fn missing_uvs_are_refused_only_when_needed() {
        let e = validate(&cube_reference(), &MeshRequirements { needs_uvs: true, ..req() }).unwrap_err();
        assert_eq!(e, MeshError::MissingUvs);
        assert!(e.to_string().contains("no texture coordinates"));
        let mut m = cube_reference();
        m.uvs = Some(vec![[0.0, 0.0]; 8]);
        assert!(validate(&m, &MeshRequirements { needs_uvs: true, ..req() }).is_ok());
        m.uvs = Some(vec![[0.0, 0.0]; 7]);
        assert!(matches!(validate(&m, &req()), Err(MeshError::AttributeLength { attribute: "uvs", len: 7, .. })));
    }

    #[test]
    fn a_mesh_of_only_degenerate_triangles_is_empty() {
        let m = Mesh { positions_m: vec![[0.0; 3], [1.0, 0.0, 0.0]], triangles: vec![[0, 1, 1]], ..Default::default() };
        assert_eq!(validate(&m, &req()).unwrap_err(), MeshError::Empty { after_repair: true });
    }
}
