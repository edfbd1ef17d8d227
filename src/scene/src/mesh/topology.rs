//! Adjacency on the surface. Vertices are welded by exact position first: a UV seam
//! (two vertices, one point) is not a boundary, and the surface-light-field core
//! parameterises each triangle ring over the whole ring around a point, seam or not.

use super::geometry::Mesh;
use std::collections::HashMap;

/// A surface edge: the two position-class ids (see [`Mesh::position_classes`]), lower first.
pub type Edge = [u32; 2];

fn position_key(p: [f64; 3]) -> [u64; 3] {
    // +0.0 folds −0 into +0, so they weld.
    p.map(|x| (x + 0.0).to_bits())
}

impl Mesh {
    /// For each vertex, the lowest index of a vertex at bit-identical position. Exact,
    /// not within a tolerance: a tolerance would weld what a scan meant to keep apart.
    pub fn position_classes(&self) -> Vec<u32> {
        let mut first: HashMap<[u64; 3], u32> = HashMap::with_capacity(self.positions_m.len());
        self.positions_m.iter().enumerate().map(|(i, &p)| *first.entry(position_key(p)).or_insert(i as u32)).collect()
    }

    /// Each triangle's corners as position classes; `None` for one with an out-of-range index.
    pub(crate) fn class_triangles(&self, class: &[u32]) -> Vec<Option<[u32; 3]>> {
        self.triangles
            .iter()
            .map(|t| Some([*class.get(t[0] as usize)?, *class.get(t[1] as usize)?, *class.get(t[2] as usize)?]))
            .collect()
    }

    /// Surface edge → triangles on it (indices into `triangles`, ascending). A closed
    /// 2-manifold has exactly two per edge; one is a boundary, three or more non-manifold.
    /// Triangles with an out-of-range index or a repeated corner contribute nothing.
    pub fn edge_faces(&self) -> HashMap<Edge, Vec<usize>> {
        let class = self.position_classes();
        let mut map: HashMap<Edge, Vec<usize>> = HashMap::with_capacity(self.triangles.len() * 3 / 2);
        for (t, ct) in self.class_triangles(&class).into_iter().enumerate() {
            let Some(c) = ct else { continue };
            for k in 0..3 {
                let (a, b) = (c[k], c[(k + 1) % 3]);
                if a != b {
                    map.entry([a.min(b), a.max(b)]).or_default().push(t);
                }
            }
        }
        map
    }

    /// The triangle ring of each vertex: every triangle touching its position (so both
    /// sides of a seam), ascending. Out-of-range corners are skipped.
    pub fn vertex_rings(&self) -> Vec<Vec<usize>> {
        let class = self.position_classes();
        let mut by_class: Vec<Vec<usize>> = vec![Vec::new(); self.positions_m.len()];
        for (t, ct) in self.class_triangles(&class).into_iter().enumerate() {
            let Some(c) = ct else { continue };
            for (k, &v) in c.iter().enumerate() {
                // A corner repeated within one triangle is one membership.
                if !c[..k].contains(&v) {
                    by_class[v as usize].push(t);
                }
            }
        }
        (0..self.positions_m.len()).map(|i| by_class[class[i] as usize].clone()).collect()
    }

    /// Edges in more than two triangles, sorted, each with its triangles.
    pub fn non_manifold_edges(&self) -> Vec<(Edge, Vec<usize>)> {
        let mut v: Vec<_> = self.edge_faces().into_iter().filter(|(_, f)| f.len() > 2).collect();
        v.sort();
        v
    }

    /// Every surface edge in exactly two triangles, consistently oriented (each
    /// directed edge appears once), and every vertex's ring a single fan: a closed,
    /// oriented 2-manifold.
    pub fn is_closed_manifold(&self) -> bool {
        let class = self.position_classes();
        let cts = self.class_triangles(&class);
        let mut directed: HashMap<[u32; 2], usize> = HashMap::new();
        for c in &cts {
            let Some(c) = c else { return false };
            for k in 0..3 {
                *directed.entry([c[k], c[(k + 1) % 3]]).or_default() += 1;
            }
        }
        let edges_ok = directed.iter().all(|(&[a, b], &n)| a != b && n == 1 && directed.get(&[b, a]) == Some(&1));
        edges_ok && self.vertex_links_are_cycles(&cts)
    }

    /// Around each position the opposite edges of its triangles must form one cycle;
    /// two cones touching at a vertex (a "bowtie") pass the edge test but not this one.
    fn vertex_links_are_cycles(&self, cts: &[Option<[u32; 3]>]) -> bool {
        let mut link: HashMap<u32, HashMap<u32, u32>> = HashMap::new();
        for c in cts.iter().flatten() {
            for k in 0..3 {
                // The edge opposite c[k], oriented: next → next-next.
                link.entry(c[k]).or_default().insert(c[(k + 1) % 3], c[(k + 2) % 3]);
            }
        }
        link.values().all(|next| {
            let Some((&start, _)) = next.iter().next() else { return true };
            let (mut v, mut steps) = (start, 0usize);
            loop {
                match next.get(&v) {
                    Some(&w) => v = w,
                    None => return false,
                }
                steps += 1;
                if v == start {
                    return steps == next.len();
                }
                if steps > next.len() {
                    return false;
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron, outward winding.
    pub(crate) fn tetra() -> Mesh {
        Mesh {
            positions_m: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
            ..Default::default()
        }
    }

    #[test]
    fn a_tetrahedron_is_closed_with_three_triangles_in_each_ring() {
        let m = tetra();
        assert!(m.is_closed_manifold());
        assert!(m.signed_volume_m3() > 0.0);
        assert_eq!(m.edge_faces().len(), 6);
        assert!(m.edge_faces().values().all(|f| f.len() == 2));
        assert_eq!(m.vertex_rings()[0], vec![0, 1, 2]);
        assert!(m.non_manifold_edges().is_empty());
    }

    #[test]
    fn a_seam_vertex_is_welded_and_an_open_mesh_is_not_closed() {
        let mut m = tetra();
        // Split vertex 3 into 3 and a seam twin 4 used by the last face.
        m.positions_m.push(m.positions_m[3]);
        m.triangles[3] = [1, 2, 4];
        assert_eq!(m.position_classes()[4], 3);
        assert!(m.is_closed_manifold(), "a seam is not a boundary");
        assert_eq!(m.vertex_rings()[4], vec![1, 2, 3]);
        m.triangles.pop();
        assert!(!m.is_closed_manifold());
    }

    #[test]
    fn two_tetrahedra_touching_at_a_vertex_are_not_a_manifold() {
        let mut m = tetra();
        let t2 = tetra();
        // A second tetrahedron mirrored through vertex 0 (mirroring flips winding, so
        // swap two corners to keep it outward).
        let base = m.positions_m.len() as u32;
        m.positions_m.extend(t2.positions_m[1..].iter().map(|p| [-p[0], -p[1], -p[2]]));
        let map = |i: u32| if i == 0 { 0 } else { base + i - 1 };
        m.triangles.extend(t2.triangles.iter().map(|t| [map(t[0]), map(t[2]), map(t[1])]));
        assert!(m.edge_faces().values().all(|f| f.len() == 2), "every edge is fine");
        assert!(m.signed_volume_m3() > 0.0);
        assert!(!m.is_closed_manifold(), "but vertex 0 is a bowtie");
    }

    #[test]
    fn a_third_face_on_an_edge_is_non_manifold_and_a_flipped_face_is_not_oriented() {
        let mut m = tetra();
        m.positions_m.push([1.0, 1.0, 1.0]);
        m.triangles.push([0, 1, 4]);
        assert_eq!(m.non_manifold_edges(), vec![([0, 1], vec![0, 1, 4])]);
        let mut f = tetra();
        f.triangles[0] = [0, 1, 2];
        assert!(!f.is_closed_manifold());
    }
}
