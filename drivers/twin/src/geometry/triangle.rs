//! Ray–triangle intersection, Möller–Trumbore (1997), in f64.
//!
//! Tolerances, and why:
//! - **Parallel**: a ray is taken as parallel to the triangle (no hit) when
//!   |det| ≤ `PARALLEL_TOLERANCE` · |e1| |e2| |d|, i.e. when the sine of the angle
//!   between the ray and the plane is below ~1e-12 — scale-free, so a 40 mm object and a
//!   4 m one behave alike.
//! - **Edges**: the barycentric tests accept u, v ≥ −`BARYCENTRIC_TOLERANCE` and
//!   u + v ≤ 1 + `BARYCENTRIC_TOLERANCE` (1e-12). Two triangles sharing an edge both
//!   accept a ray through it, so no ray slips between them ("watertight enough"): the
//!   rounding error of u and v in f64 is ~1e-16 relative, far inside the margin, and the
//!   margin widens a triangle by 1e-12 of its size, far below any tessellation error.
//! - **Range**: hits with `t_min_m < t < t_max_m` only (open interval): the caller
//!   chooses `t_min_m` to step off the surface a ray starts on.

use super::vec3::{cross, dot, norm, sub};

pub const PARALLEL_TOLERANCE: f64 = 1e-12;
pub const BARYCENTRIC_TOLERANCE: f64 = 1e-12;

/// Where along the ray, and the weights (u, v) of corners 1 and 2 (corner 0 has
/// 1 − u − v).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    pub t_m: f64,
    pub u: f64,
    pub v: f64,
}

/// Intersection of the ray `origin + t dir` with triangle (p0, p1, p2), both sides.
pub fn intersect_triangle(
    origin_m: [f64; 3],
    dir: [f64; 3],
    corners_m: &[[f64; 3]; 3],
    t_min_m: f64,
    t_max_m: f64,
) -> Option<TriangleHit> {
    let [p0, p1, p2] = *corners_m;
    let e1 = sub(p1, p0);
    let e2 = sub(p2, p0);
    let pvec = cross(dir, e2);
    let det = dot(e1, pvec);
    let scale = norm(e1) * norm(e2) * norm(dir);
    // `!(a > b)` also refuses NaN (a degenerate or non-finite triangle).
    if !(det.abs() > PARALLEL_TOLERANCE * scale) {
        return None;
    }
    let inv_det = 1.0 / det;
    let tvec = sub(origin_m, p0);
    let u = dot(tvec, pvec) * inv_det;
    if !(-BARYCENTRIC_TOLERANCE..=1.0 + BARYCENTRIC_TOLERANCE).contains(&u) {
        return None;
    }
    let qvec = cross(tvec, e1);
    let v = dot(dir, qvec) * inv_det;
    if !(v >= -BARYCENTRIC_TOLERANCE && u + v <= 1.0 + BARYCENTRIC_TOLERANCE) {
        return None;
    }
    let t_m = dot(e2, qvec) * inv_det;
    (t_m > t_min_m && t_m < t_max_m).then_some(TriangleHit { t_m, u, v })
}
