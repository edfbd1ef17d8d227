//! The mesh type and its geometric helpers. Positions are metres in the board frame B
//! (image-formation.md): the mesh turns with the board.

use crate::hash::ContentHash;

/// A triangle mesh with one index per corner for every attribute: vertex `i` has
/// position `positions_m[i]`, normal `normals[i]`, uv `uvs[i]`. A UV seam is therefore a
/// pair of vertices at one position; the topology helpers weld by position so a seam
/// is not mistaken for a boundary.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    pub positions_m: Vec<[f64; 3]>,
    /// Unit normals, outward.
    pub normals: Option<Vec<[f64; 3]>>,
    pub uvs: Option<Vec<[f64; 2]>>,
    /// Counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Axis-aligned bounds in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min_m: [f64; 3],
    pub max_m: [f64; 3],
}

impl Aabb {
    pub fn diagonal_m(&self) -> f64 {
        norm(sub(self.max_m, self.min_m))
    }
    pub fn centre_m(&self) -> [f64; 3] {
        scale(add(self.min_m, self.max_m), 0.5)
    }
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
/// Unit vector, or `None` for a zero (or non-finite) one.
pub(crate) fn normalized(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| scale(a, 1.0 / n))
}

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions_m.len()
    }

    /// Bounds of the finite positions; `None` for a mesh with none.
    pub fn bounding_box(&self) -> Option<Aabb> {
        let mut it = self.positions_m.iter().filter(|p| p.iter().all(|c| c.is_finite()));
        let first = *it.next()?;
        let mut b = Aabb { min_m: first, max_m: first };
        for p in it {
            for (k, &c) in p.iter().enumerate() {
                b.min_m[k] = b.min_m[k].min(c);
                b.max_m[k] = b.max_m[k].max(c);
            }
        }
        Some(b)
    }

    /// The corners of triangle `t`, or `None` if an index is out of range (validation
    /// refuses such meshes; the helpers must not panic before it runs).
    pub fn corners_m(&self, t: usize) -> Option<[[f64; 3]; 3]> {
        let tri = self.triangles.get(t)?;
        let p = |i: u32| self.positions_m.get(i as usize).copied();
        Some([p(tri[0])?, p(tri[1])?, p(tri[2])?])
    }

    /// Twice the area times the unit normal: the one cross product both need.
    fn area_vector(&self, t: usize) -> [f64; 3] {
        match self.corners_m(t) {
            Some([a, b, c]) => cross(sub(b, a), sub(c, a)),
            None => [0.0; 3],
        }
    }

    /// Area of each triangle in m² (0 for one with an out-of-range index).
    pub fn triangle_areas_m2(&self) -> Vec<f64> {
        (0..self.triangles.len()).map(|t| 0.5 * norm(self.area_vector(t))).collect()
    }

    /// Unit normal of each triangle by its winding; `None` for a degenerate one.
    pub fn triangle_normals(&self) -> Vec<Option<[f64; 3]>> {
        (0..self.triangles.len()).map(|t| normalized(self.area_vector(t))).collect()
    }

    pub fn surface_area_m2(&self) -> f64 {
        self.triangle_areas_m2().iter().sum()
    }

    /// Volume enclosed, in m³, by the divergence theorem: positive when the triangles
    /// wind counter-clockwise seen from outside (normals outward).
    pub fn signed_volume_m3(&self) -> f64 {
        (0..self.triangles.len()).filter_map(|t| self.corners_m(t)).map(|[a, b, c]| dot(a, cross(b, c)) / 6.0).sum()
    }

    /// Area-weighted vertex normals. Vertices at one position (a UV seam) share the
    /// normal of the surface there, so shading does not crease along seams. A vertex
    /// in no non-degenerate triangle gets `[0, 0, 0]`.
    pub fn vertex_normals_area_weighted(&self) -> Vec<[f64; 3]> {
        let class = self.position_classes();
        let mut acc = vec![[0.0; 3]; self.positions_m.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            // The unnormalised cross product is already area-weighted.
            let w = self.area_vector(t);
            for &i in tri {
                if let Some(&c) = class.get(i as usize) {
                    acc[c as usize] = add(acc[c as usize], w);
                }
            }
        }
        (0..self.positions_m.len()).map(|i| normalized(acc[class[i] as usize]).unwrap_or([0.0; 3])).collect()
    }

    /// sha256 of a canonical encoding: a tag, the counts, each position, normal and uv
    /// as little-endian f64 (−0 written as +0 so equal meshes hash equal), then the
    /// triangles as little-endian u32. Anything that changes the surface changes it.
    pub fn content_hash(&self) -> ContentHash {
        let mut bytes = Vec::with_capacity(16 + self.positions_m.len() * 64 + self.triangles.len() * 12);
        let f = |bytes: &mut Vec<u8>, x: f64| bytes.extend_from_slice(&(x + 0.0).to_le_bytes());
        bytes.extend_from_slice(b"vilcap-mesh-v1\0");
        bytes.extend_from_slice(&(self.positions_m.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&(self.triangles.len() as u64).to_le_bytes());
        bytes.push(self.normals.is_some() as u8);
        bytes.push(self.uvs.is_some() as u8);
        for p in &self.positions_m {
            p.iter().for_each(|&x| f(&mut bytes, x));
        }
        if let Some(ns) = &self.normals {
            bytes.extend_from_slice(&(ns.len() as u64).to_le_bytes());
            ns.iter().flatten().for_each(|&x| f(&mut bytes, x));
        }
        if let Some(uvs) = &self.uvs {
            bytes.extend_from_slice(&(uvs.len() as u64).to_le_bytes());
            uvs.iter().flatten().for_each(|&x| f(&mut bytes, x));
        }
        for t in &self.triangles {
            t.iter().for_each(|i| bytes.extend_from_slice(&i.to_le_bytes()));
        }
        ContentHash::of(&bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_triangle() -> Mesh {
        Mesh {
            positions_m: vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
            ..Default::default()
        }
    }

    #[test]
    fn area_normal_and_bounds_of_a_right_triangle() {
        let m = one_triangle();
        assert_eq!(m.triangle_areas_m2(), vec![1.0]);
        assert_eq!(m.triangle_normals(), vec![Some([0.0, 0.0, 1.0])]);
        let b = m.bounding_box().unwrap();
        assert_eq!((b.min_m, b.max_m), ([0.0; 3], [2.0, 1.0, 0.0]));
        assert!((b.diagonal_m() - 5f64.sqrt()).abs() < 1e-12);
        assert_eq!(m.vertex_normals_area_weighted()[1], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn helpers_do_not_panic_on_an_out_of_range_index() {
        let mut m = one_triangle();
        m.triangles.push([0, 1, 99]);
        assert_eq!(m.triangle_areas_m2()[1], 0.0);
        assert_eq!(m.triangle_normals()[1], None);
        assert_eq!(m.vertex_normals_area_weighted().len(), 3);
    }

    #[test]
    fn content_hash_changes_when_a_vertex_moves_and_not_otherwise() {
        let m = one_triangle();
        let mut moved = m.clone();
        assert_eq!(m.content_hash(), moved.content_hash());
        moved.positions_m[2][1] += 1e-12;
        assert_ne!(m.content_hash(), moved.content_hash());
        let mut zero = m.clone();
        zero.positions_m[0] = [-0.0, 0.0, 0.0];
        assert_eq!(m.content_hash(), zero.content_hash(), "−0 and +0 are the same surface");
        let mut flipped = m.clone();
        flipped.triangles[0] = [0, 2, 1];
        assert_ne!(m.content_hash(), flipped.content_hash());
        assert!(m.content_hash().0.starts_with("sha256:"));
    }
}
