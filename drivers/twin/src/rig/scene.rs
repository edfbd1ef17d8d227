//! The rig at one pose: what a ray can hit (object, board, mirror sphere, boxes,
//! screen) and whether a segment is blocked. The object's BVH is in B; rays are moved
//! into B with `board_from_world` (rigid, so distances are unchanged).

use nalgebra::Isometry3;
use vilcap_scene::material::Material;

use super::screen::{hit_box, hit_screen};
use super::vecm::{add_scaled, dot, inv_point, inv_vector, point, sub, vector};
use super::world::{BoardPlane, BoxOccluder, MirrorSphere, RigSurface, RigWorld};
use crate::geometry::{Bvh, Ray};

/// The BRDF at one shading point.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Brdf {
    Material(Material),
    Lambertian([f64; 3]),
}

impl Brdf {
    /// f(ωi, ωo), cosine not included; 0 unless both are above the surface.
    pub fn eval(&self, n: [f64; 3], wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
        match self {
            Brdf::Material(m) => m.eval(n, wi, wo),
            Brdf::Lambertian(rho) => {
                if dot(n, wi) > 0.0 && dot(n, wo) > 0.0 {
                    rho.map(|r| r / std::f64::consts::PI)
                } else {
                    [0.0; 3]
                }
            }
        }
    }
}

/// A surface point to shade, all in W.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShadePoint {
    pub position_m: [f64; 3],
    /// Where shadow rays start (terminator-safe origin on the object).
    pub origin_m: [f64; 3],
    pub normal: [f64; 3],
    pub wo: [f64; 3],
    pub brdf: Brdf,
}

/// What a primary ray hits first.
#[derive(Debug, Clone, Copy)]
pub(crate) enum PrimaryHit {
    Object(ShadePoint),
    Board(ShadePoint),
    /// Hit point and unit outward normal on the sphere, incoming direction.
    Sphere { point_m: [f64; 3], normal: [f64; 3], dir: [f64; 3] },
    Screen { point_m: [f64; 3], panel: usize },
    /// A body, or a back face seen through a hole: black.
    Dark,
    /// Nothing of the rig: the room beyond it (room.rs; black without a room).
    Room,
}

pub(crate) struct PoseScene<'a> {
    pub world: &'a RigWorld,
    pub bvh: Option<&'a Bvh>,
    pub world_from_board: Isometry3<f64>,
    pub boxes: Vec<BoxOccluder>,
    /// Shadow rays ignore object hits nearer than this (1e-9 of the object's size).
    pub self_hit_m: f64,
    /// Bounding spheres (centre, radius) of the analytic occluders: boxes, mirror
    /// sphere, board.
    pub occluder_spheres: Vec<([f64; 3], f64)>,
}

pub(crate) fn hit_sphere(s: &MirrorSphere, origin: [f64; 3], dir: [f64; 3]) -> Option<f64> {
    let oc = sub(origin, s.centre_m);
    let b = dot(oc, dir);
    let c = dot(oc, oc) - s.radius_m * s.radius_m;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    // Outside the sphere only the near root; a ray leaving the surface (c ≈ 0) misses.
    let t = -b - sq;
    (t > 1e-12 * s.radius_m).then_some(t)
}

/// The ray's distance to the board and the point's plane (x, y), if it hits.
fn hit_board(b: &BoardPlane, world_from_board: &Isometry3<f64>, origin: [f64; 3], dir: [f64; 3]) -> Option<(f64, [f64; 2])> {
    let wfp = world_from_board * b.board_from_plane;
    let o = inv_point(&wfp, origin);
    let d = inv_vector(&wfp, dir);
    if d[2].abs() < 1e-300 {
        return None;
    }
    let t = -o[2] / d[2];
    let q = [o[0] + t * d[0], o[1] + t * d[1]];
    (t > 1e-9 && q[0].abs() <= b.half_width_m && q[1].abs() <= b.half_height_m).then_some((t, q))
}

impl PoseScene<'_> {
    fn board_ray(&self, origin: [f64; 3], dir: [f64; 3]) -> Option<Ray> {
        Ray::new(inv_point(&self.world_from_board, origin), inv_vector(&self.world_from_board, dir)).ok()
    }

    /// Is the segment from `origin` along unit `dir` blocked before `max_t`?
    /// Object (past the self-hit distance), board, sphere and boxes; the screen is the
    /// light, so it is not an occluder.
    pub fn blocked(&self, origin: [f64; 3], dir: [f64; 3], max_t: f64) -> bool {
        self.blocked_analytic(origin, dir, max_t) || self.blocked_by_object(origin, dir, max_t)
    }

    /// Blocked by the sphere, a box or the board (cheap, closed-form tests).
    pub fn blocked_analytic(&self, origin: [f64; 3], dir: [f64; 3], max_t: f64) -> bool {
        if let Some(s) = &self.world.mirror_sphere {
            if hit_sphere(s, origin, dir).is_some_and(|t| t < max_t) {
                return true;
            }
        }
        if self.boxes.iter().any(|b| hit_box(b, origin, dir, max_t).is_some()) {
            return true;
        }
        if let Some(b) = &self.world.board {
            if hit_board(b, &self.world_from_board, origin, dir).is_some_and(|(t, _)| t < max_t) {
                return true;
            }
        }
        false
    }

    /// Is the segment blocked by the object alone? For segments whose cone is known to
    /// stay clear of every analytic occluder's bounding sphere (shade.rs).
    pub fn blocked_by_object(&self, origin: [f64; 3], dir: [f64; 3], max_t: f64) -> bool {
        match (self.bvh, self.board_ray(origin, dir)) {
            (Some(bvh), Some(ray)) => bvh.occluded_between(&ray, self.self_hit_m, max_t),
            _ => false,
        }
    }

    /// The first thing a camera ray (unit `dir`) hits.
    pub fn primary(&self, origin: [f64; 3], dir: [f64; 3]) -> PrimaryHit {
        let mut best_t = f64::INFINITY;
        let mut best = PrimaryHit::Room;
        if let (Some(bvh), Some(ray)) = (self.bvh, self.board_ray(origin, dir)) {
            if let Some(h) = bvh.closest_hit(&ray) {
                best_t = h.t_m;
                best = match (h.front_face, self.world.object.as_ref()) {
                    (true, Some(obj)) => {
                        let brdf = match &obj.surface {
                            RigSurface::Material(m) => Brdf::Material(m.material_at(h.uv.unwrap_or([0.0, 0.0]))),
                            RigSurface::Lambertian { albedo_rel } => Brdf::Lambertian(*albedo_rel),
                        };
                        PrimaryHit::Object(ShadePoint {
                            position_m: point(&self.world_from_board, h.position_m),
                            origin_m: point(&self.world_from_board, bvh.shadow_origin(&h)),
                            normal: vector(&self.world_from_board, h.shading_normal),
                            wo: dir.map(|c| -c),
                            brdf,
                        })
                    }
                    // A back face is seen only through a hole: dark, like the ground truth.
                    _ => PrimaryHit::Dark,
                };
            }
        }
        if let Some(b) = &self.world.board {
            if let Some((t, q)) = hit_board(b, &self.world_from_board, origin, dir).filter(|(t, _)| *t < best_t) {
                best_t = t;
                let n = vector(&(self.world_from_board * b.board_from_plane), [0.0, 0.0, 1.0]);
                let p = add_scaled(origin, dir, t);
                best = if dot(n, dir) < 0.0 {
                    let albedo = b.albedo_at(q[0], q[1]);
                    PrimaryHit::Board(ShadePoint { position_m: p, origin_m: add_scaled(p, n, 1e-9), normal: n, wo: dir.map(|c| -c), brdf: Brdf::Lambertian([albedo; 3]) })
                } else {
                    PrimaryHit::Dark
                };
            }
        }
        if let Some(s) = &self.world.mirror_sphere {
            if let Some(t) = hit_sphere(s, origin, dir).filter(|t| *t < best_t) {
                best_t = t;
                let p = add_scaled(origin, dir, t);
                let n = sub(p, s.centre_m).map(|c| c / s.radius_m);
                best = PrimaryHit::Sphere { point_m: p, normal: n, dir };
            }
        }
        for b in &self.boxes {
            if let Some(t) = hit_box(b, origin, dir, best_t) {
                best_t = t;
                best = PrimaryHit::Dark;
            }
        }
        if let Some((panel, t, _)) = hit_screen(&self.world.screen.panels, origin, dir) {
            if t < best_t {
                best = PrimaryHit::Screen { point_m: add_scaled(origin, dir, t), panel };
            }
        }
        best
    }
}

/// Unpolarised Fresnel reflectance of a conductor with index η + iκ at incidence
/// cosine `cos_i` (exact; e.g. Pharr, Jakob & Humphreys, PBRT 3rd ed. §8.2.1).
pub fn conductor_fresnel(cos_i: f64, eta: f64, kappa: f64) -> f64 {
    let c = cos_i.clamp(0.0, 1.0);
    let (c2, s2) = (c * c, 1.0 - c * c);
    let t0 = eta * eta - kappa * kappa - s2;
    let a2b2 = (t0 * t0 + 4.0 * eta * eta * kappa * kappa).sqrt();
    let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
    let rs = (a2b2 + c2 - 2.0 * a * c) / (a2b2 + c2 + 2.0 * a * c);
    let t3 = c2 * a2b2 + s2 * s2;
    let t4 = 2.0 * a * c * s2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    0.5 * (rs + rp)
}

pub(crate) fn sphere_fresnel(s: &MirrorSphere, cos_i: f64) -> [f64; 3] {
    [0, 1, 2].map(|c| conductor_fresnel(cos_i, s.eta[c], s.kappa[c]))
}
