//! Shadow rays, made cheap by what one pixel already knows.
//!
//! Every shadow ray of a pixel starts at the same origin `o` (the terminator-corrected
//! point, geometry/terminator.rs) and goes into the upper half-space of the same shading
//! normal `n` (the shader traces only directions with n·ω > 0). A hit at distance t > 0
//! is at height t (n·ω) > 0 above the plane through `o` with normal `n`, so a triangle
//! whose three corners all lie at or below that plane cannot block any of them:
//!
//! ```text
//! candidate(T)  ⇔  max_k n·(p_k − o) > −ε,   ε = 1e-9 · object size (rounding margin)
//! ```
//!
//! The candidates are collected once per pixel from a BVH of our own (the geometry BVH
//! keeps its nodes private), culling whole boxes by the same plane test. A convex
//! region has none (a tessellated sphere's neighbours lie below the tangent plane of the
//! smooth sphere that `o` sits on), so its pixels trace no ray at all. Otherwise the
//! candidates' corners, seen from `o`, fit in a cone (axis a, half-angle β): a direction
//! more than β from a cannot reach them. Only the rays left over are intersected, with
//! Möller–Trumbore and the geometry module's tolerances, against the candidates (few)
//! or the BVH with the plane cull (many). The answer is the geometry BVH's
//! `occluded_between(ray, 1e-9 · size, ∞)` for every ray that does not graze a surface
//! within rounding (tested against it).

use vilcap_scene::mesh::Mesh;

use crate::geometry::aabb::ray_hits_aabb;
use crate::geometry::bvh_build::{build, Built, Node};
use crate::geometry::vec3::{cross, dot, norm, sub};
use crate::geometry::{BARYCENTRIC_TOLERANCE, PARALLEL_TOLERANCE};

/// Up to this many candidates are tested one by one; more go through the BVH.
const BRUTE_FORCE_MAX: usize = 24;
/// Past this many candidates, no cone is made (and the list is not complete).
const CONE_MAX: usize = 256;

#[derive(Debug, Clone, Copy)]
struct Tri {
    p0: [f64; 3],
    e1: [f64; 3],
    e2: [f64; 3],
    /// PARALLEL_TOLERANCE · |e1| |e2| (rays are unit): triangle.rs's parallel test.
    parallel_tol: f64,
}

/// The mesh's triangles for shadow rays, in an order of their own.
pub(crate) struct Occluders {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
    corners: Vec<[[f64; 3]; 3]>,
    /// ε of the module doc and the shadow rays' t_min.
    margin_m: f64,
}

impl Occluders {
    /// Corners of triangles with an index out of range are skipped (the geometry BVH
    /// has refused such a mesh before a render gets here).
    pub fn build(mesh: &Mesh, margin_m: f64) -> Occluders {
        let corners: Vec<[[f64; 3]; 3]> = (0..mesh.triangles.len()).filter_map(|t| mesh.corners_m(t)).collect();
        // The geometry BVH's own build (median split, leaves of 4), over these corners.
        let Built { nodes, order } = build(&corners);
        let corners: Vec<[[f64; 3]; 3]> = order.iter().map(|&t| corners[t as usize]).collect();
        let tris = corners
            .iter()
            .map(|c| {
                let (e1, e2) = (sub(c[1], c[0]), sub(c[2], c[0]));
                Tri { p0: c[0], e1, e2, parallel_tol: PARALLEL_TOLERANCE * norm(e1) * norm(e2) }
            })
            .collect();
        Occluders { nodes, tris, corners, margin_m }
    }

    /// Everything one pixel needs for its shadow rays from `origin` above normal `n`.
    pub fn for_point<'s>(&'s self, origin: [f64; 3], n: [f64; 3], scratch: &'s mut Vec<u32>) -> PointOccluders<'s> {
        scratch.clear();
        let height = |p: [f64; 3]| dot(sub(p, origin), n);
        let mut stack = [0u32; 64];
        let mut top = usize::from(!self.nodes.is_empty());
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            // The box's highest point along n.
            let hi = [0, 1, 2].map(|k| if n[k] > 0.0 { node.max_m[k] } else { node.min_m[k] });
            if !(height(hi) > -self.margin_m) {
                continue;
            }
            if node.count > 0 {
                for t in node.first..node.first + node.count {
                    if self.corners[t as usize].iter().any(|&p| height(p) > -self.margin_m) {
                        scratch.push(t);
                    }
                }
                if scratch.len() > CONE_MAX {
                    // Many candidates: rays go through the BVH, and a cone around so
                    // many triangles would rarely cull; stop collecting.
                    break;
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.first;
                stack[top + 1] = node.first + 1;
                top += 2;
            }
        }
        // The cone around the candidates' corners, seen from the origin.
        let (mut axis, mut cos_beta) = ([0.0; 3], 1.0f64);
        let mut cone = !scratch.is_empty() && scratch.len() <= CONE_MAX;
        for &t in scratch.iter() {
            for p in self.corners[t as usize] {
                let d = sub(p, origin);
                let len = norm(d);
                if !(len > self.margin_m) {
                    cone = false;
                }
                for k in 0..3 {
                    axis[k] += d[k] / len.max(f64::MIN_POSITIVE);
                }
            }
        }
        if cone {
            let len = norm(axis);
            if len > 0.0 {
                axis = axis.map(|a| a / len);
                for &t in scratch.iter() {
                    for p in self.corners[t as usize] {
                        let d = sub(p, origin);
                        cos_beta = cos_beta.min(dot(d, axis) / norm(d));
                    }
                }
                // Margin for rounding in the cosines (1e-9 rad is far below any cell).
                cos_beta -= 1e-9;
            } else {
                cone = false;
            }
        }
        if !cone || cos_beta <= 0.0 {
            // Half a sphere or more: the cone culls nothing (a cone wider than π/2 is
            // not convex, and would not bound the triangles between its corners).
            cos_beta = -1.0;
            axis = [0.0; 3];
        }
        PointOccluders { occ: self, origin, n, candidates: scratch.as_slice(), axis, cos_beta }
    }

    fn hits(&self, t: usize, origin: [f64; 3], dir: [f64; 3]) -> bool {
        let tri = &self.tris[t];
        let pvec = cross(dir, tri.e2);
        let det = dot(tri.e1, pvec);
        if !(det.abs() > tri.parallel_tol) {
            return false;
        }
        let inv_det = 1.0 / det;
        let tvec = sub(origin, tri.p0);
        let u = dot(tvec, pvec) * inv_det;
        if !(-BARYCENTRIC_TOLERANCE..=1.0 + BARYCENTRIC_TOLERANCE).contains(&u) {
            return false;
        }
        let qvec = cross(tvec, tri.e1);
        let v = dot(dir, qvec) * inv_det;
        if !(v >= -BARYCENTRIC_TOLERANCE && u + v <= 1.0 + BARYCENTRIC_TOLERANCE) {
            return false;
        }
        dot(tri.e2, qvec) * inv_det > self.margin_m
    }
}

/// One pixel's shadow-ray context (module doc).
pub(crate) struct PointOccluders<'a> {
    occ: &'a Occluders,
    origin: [f64; 3],
    n: [f64; 3],
    candidates: &'a [u32],
    axis: [f64; 3],
    /// cos β of the candidates' cone; −1 when it culls nothing.
    cos_beta: f64,
}

impl PointOccluders<'_> {
    /// Can no direction within `radius` (given as cos, sin) of unit `axis` be blocked?
    pub fn cone_is_clear(&self, axis: [f64; 3], cos_r: f64, sin_r: f64) -> bool {
        if self.candidates.is_empty() {
            return true;
        }
        if self.cos_beta <= -1.0 {
            return false;
        }
        // angle(axis, a) > β + r  ⇔  cos(angle) < cos(β + r), with β + r < π.
        let sin_beta = (1.0 - self.cos_beta * self.cos_beta).max(0.0).sqrt();
        let cos_sum = self.cos_beta * cos_r - sin_beta * sin_r;
        let sin_sum = sin_beta * cos_r + self.cos_beta * sin_r;
        sin_sum > 0.0 && dot(axis, self.axis) < cos_sum
    }

    /// Is the unit direction `dir` (n·dir > 0) blocked?
    pub fn occluded(&self, dir: [f64; 3]) -> bool {
        if self.candidates.is_empty() || (self.cos_beta > -1.0 && dot(dir, self.axis) < self.cos_beta) {
            return false;
        }
        if self.candidates.len() <= BRUTE_FORCE_MAX {
            return self.candidates.iter().any(|&t| self.occ.hits(t as usize, self.origin, dir));
        }
        self.traverse(dir)
    }

    fn traverse(&self, dir: [f64; 3]) -> bool {
        let occ = self.occ;
        let inv = dir.map(|d| 1.0 / d);
        let mut stack = [0u32; 64];
        let mut top = usize::from(!occ.nodes.is_empty());
        while top > 0 {
            top -= 1;
            let node = &occ.nodes[stack[top] as usize];
            let hi = [0, 1, 2].map(|k| if self.n[k] > 0.0 { node.max_m[k] } else { node.min_m[k] });
            if !(dot(sub(hi, self.origin), self.n) > -occ.margin_m) || !ray_hits_aabb(&node.min_m, &node.max_m, self.origin, inv, 0.0, f64::INFINITY) {
                continue;
            }
            if node.count > 0 {
                for t in node.first..node.first + node.count {
                    if occ.hits(t as usize, self.origin, dir) {
                        return true;
                    }
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.first;
                stack[top + 1] = node.first + 1;
                top += 2;
            }
        }
        false
    }
}
