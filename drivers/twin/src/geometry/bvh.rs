//! A bounding-volume hierarchy over a [`Mesh`], for closest hits (camera rays) and
//! any-hit tests (shadow rays). Built once per mesh; read-only afterwards, so one BVH
//! is shared by every render thread.

use vilcap_scene::mesh::Mesh;

use super::aabb::ray_hits_aabb;
use super::bvh_build::{build, Node};
use super::error::GeometryError;
use super::hit::Hit;
use super::ray::Ray;
use super::terminator::shadow_ray_origin;
use super::triangle::{intersect_triangle, TriangleHit};
use super::vec3::{add_scaled, cross, dot, is_finite, normalized, sub};

pub struct Bvh {
    nodes: Vec<Node>,
    /// BVH order → mesh triangle index.
    order: Vec<u32>,
    /// Corners in BVH order (contiguous for the leaf loops).
    corners_m: Vec<[[f64; 3]; 3]>,
    mesh: Mesh,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh").field("nodes", &self.nodes.len()).field("triangles", &self.order.len()).finish()
    }
}


impl Bvh {
    /// Builds the hierarchy. Refuses (never panics on) an index out of range, a
    /// non-finite position, and normals or UVs whose count is not the vertex count.
    /// Degenerate triangles are kept and never hit.
    pub fn build(mesh: &Mesh) -> Result<Bvh, GeometryError> {
        let n = mesh.positions_m.len();
        if mesh.normals.as_ref().is_some_and(|v| v.len() != n) || mesh.uvs.as_ref().is_some_and(|v| v.len() != n) {
            return Err(GeometryError::InvalidMesh(format!("normals or uvs are not one per vertex ({n} vertices)")));
        }
        let mut corners = Vec::with_capacity(mesh.triangles.len());
        for t in 0..mesh.triangles.len() {
            let c = mesh
                .corners_m(t)
                .ok_or_else(|| GeometryError::InvalidMesh(format!("triangle {t} has an index out of range")))?;
            if !c.iter().all(|&p| is_finite(p)) {
                return Err(GeometryError::InvalidMesh(format!("triangle {t} has a non-finite corner")));
            }
            corners.push(c);
        }
        let built = build(&corners);
        let corners_m = built.order.iter().map(|&t| corners[t as usize]).collect();
        Ok(Bvh { nodes: built.nodes, order: built.order, corners_m, mesh: mesh.clone() })
    }

    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The closest hit with t > 0 (either side of a triangle).
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.closest_hit_between(ray, 0.0, f64::INFINITY)
    }

    /// The closest hit with `t_min_m < t < t_max_m`.
    pub fn closest_hit_between(&self, ray: &Ray, t_min_m: f64, t_max_m: f64) -> Option<Hit> {
        let mut best: Option<(usize, TriangleHit)> = None;
        let mut t_max = t_max_m;
        self.traverse(ray, t_min_m, &mut t_max, |k, h| {
            // Equal distances (a shared edge) keep the lower mesh index: deterministic,
            // and the same choice as the brute-force reference.
            let better = match best {
                None => true,
                Some((bk, bh)) => h.t_m < bh.t_m || (h.t_m == bh.t_m && self.order[k] < self.order[bk]),
            };
            if better {
                best = Some((k, h));
            }
            false
        });
        best.map(|(k, h)| self.make_hit(ray, self.order[k] as usize, h))
    }

    /// Is anything hit with 0 < t < `max_t_m`?
    pub fn occluded(&self, ray: &Ray, max_t_m: f64) -> bool {
        self.occluded_between(ray, 0.0, max_t_m)
    }

    /// Is anything hit with `t_min_m < t < t_max_m`? Stops at the first hit found.
    pub fn occluded_between(&self, ray: &Ray, t_min_m: f64, t_max_m: f64) -> bool {
        let mut found = false;
        let mut t_max = t_max_m;
        self.traverse(ray, t_min_m, &mut t_max, |_, _| {
            found = true;
            true
        });
        found
    }

    /// The closest hit by testing every triangle: the reference the BVH is tested
    /// against (same tolerances, same tie-break).
    pub fn closest_hit_brute_force(&self, ray: &Ray) -> Option<Hit> {
        let mut best: Option<(usize, TriangleHit)> = None;
        for t in 0..self.mesh.triangles.len() {
            let Some(c) = self.mesh.corners_m(t) else { continue };
            let t_max = best.map_or(f64::INFINITY, |(_, b)| b.t_m);
            if let Some(h) = intersect_triangle(ray.origin_m, ray.dir, &c, 0.0, t_max) {
                best = Some((t, h));
            }
        }
        best.map(|(t, h)| self.make_hit(ray, t, h))
    }

    /// Where a shadow ray from `hit` should start (terminator.rs): on the surface the
    /// vertex normals describe, or the hit point where the mesh has no normals.
    pub fn shadow_origin(&self, hit: &Hit) -> [f64; 3] {
        let (Some(normals), Some(c), Some(tri)) =
            (&self.mesh.normals, self.mesh.corners_m(hit.triangle), self.mesh.triangles.get(hit.triangle))
        else {
            return hit.position_m;
        };
        let ns = tri.map(|i| normals[i as usize]);
        shadow_ray_origin(&c, &ns, hit.barycentric)
    }

    /// Visits leaves the ray reaches within (t_min, *t_max), nearer child first;
    /// `on_hit(bvh_index, hit)` returns true to stop. A closest-hit visitor shrinks
    /// `*t_max` through the hits it is given (done here: every hit found is nearer).
    fn traverse(&self, ray: &Ray, t_min: f64, t_max: &mut f64, mut on_hit: impl FnMut(usize, TriangleHit) -> bool) {
        if self.nodes.is_empty() {
            return;
        }
        let inv_dir = ray.dir.map(|d| 1.0 / d);
        // Depth is ⌈log2(n/4)⌉ + 1 (median split); 64 holds any mesh that fits memory.
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if !ray_hits_aabb(&node.min_m, &node.max_m, ray.origin_m, inv_dir, t_min, *t_max) {
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                for k in first..first + node.count as usize {
                    // t_max + ε: a hit at exactly the current best distance (shared edge)
                    // must still be offered for the index tie-break.
                    let limit = *t_max + f64::EPSILON * t_max.abs();
                    if let Some(h) = intersect_triangle(ray.origin_m, ray.dir, &self.corners_m[k], t_min, limit) {
                        if on_hit(k, h) {
                            return;
                        }
                        *t_max = t_max.min(h.t_m);
                    }
                }
            } else if top + 2 <= stack.len() {
                let (l, r) = (node.first, node.first + 1);
                // Push the farther child first so the nearer one is popped next.
                let axis_near_left = {
                    let lc = &self.nodes[l as usize];
                    let rc = &self.nodes[r as usize];
                    let key = |n: &Node| dot(sub(n.min_m, ray.origin_m), ray.dir) + dot(sub(n.max_m, ray.origin_m), ray.dir);
                    key(lc) <= key(rc)
                };
                let (near, far) = if axis_near_left { (l, r) } else { (r, l) };
                stack[top] = far;
                stack[top + 1] = near;
                top += 2;
            }
        }
    }

    fn make_hit(&self, ray: &Ray, t: usize, h: TriangleHit) -> Hit {
        let tri = self.mesh.triangles[t];
        let c = self.mesh.corners_m(t).unwrap_or([[0.0; 3]; 3]);
        let b = [1.0 - h.u - h.v, h.u, h.v];
        let position_m = (0..3).fold([0.0; 3], |acc, i| add_scaled(acc, c[i], b[i]));
        let geometric_normal = normalized(cross(sub(c[1], c[0]), sub(c[2], c[0]))).unwrap_or([0.0, 0.0, 1.0]);
        let shading_normal = self
            .mesh
            .normals
            .as_ref()
            .and_then(|ns| normalized((0..3).fold([0.0; 3], |acc, i| add_scaled(acc, ns[tri[i] as usize], b[i]))))
            .unwrap_or(geometric_normal);
        let uv = self.mesh.uvs.as_ref().map(|uvs| {
            let mut uv = [0.0; 2];
            for i in 0..3 {
                let corner = uvs[tri[i] as usize];
                uv[0] += b[i] * corner[0];
                uv[1] += b[i] * corner[1];
            }
            uv
        });
        Hit {
            t_m: h.t_m,
            triangle: t,
            barycentric: b,
            position_m,
            geometric_normal,
            shading_normal,
            uv,
            front_face: dot(ray.dir, geometric_normal) < 0.0,
        }
    }
}
