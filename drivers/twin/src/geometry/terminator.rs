//! Where a shadow ray starts. A smooth-shaded mesh uses interpolated normals, so some
//! directions with n_s·ω > 0 point below the flat triangle and, from a point on it, would
//! hit the neighbouring triangles: a tessellated convex sphere would shadow itself near
//! its shading horizon (the "shadow terminator" artefact; for a Lambertian surface the
//! lost light is about sin²δ of the irradiance, δ the angle between the two normals).
//!
//! The fix (Hanika, "Hacking the shadow terminator", Ray Tracing Gems II, 2021): move the
//! origin onto the curved surface the vertex normals describe. Project the point onto the
//! tangent plane of each corner (only outward: a point already above a plane stays), and
//! blend the projections with the barycentric weights. The result is quadratic in the
//! barycentrics, equals the corner at a corner, and lies on the sphere to second order
//! for a sphere's exact normals — so rays above the shading plane leave an inscribed
//! convex polyhedron instead of clipping it. Concave regions are not lit by this: the
//! offset is at most the triangle's sagitta and points outward.

use super::vec3::{add_scaled, dot, sub};

/// The shadow-ray origin for a point with `barycentric` weights on the triangle with
/// `corners_m` and unit vertex `normals`.
pub fn shadow_ray_origin(corners_m: &[[f64; 3]; 3], normals: &[[f64; 3]; 3], barycentric: [f64; 3]) -> [f64; 3] {
    let p = (0..3).fold([0.0; 3], |acc, i| add_scaled(acc, corners_m[i], barycentric[i]));
    let mut out = [0.0; 3];
    for i in 0..3 {
        // Height of p above corner i's tangent plane; only a negative one is corrected.
        let below = dot(sub(p, corners_m[i]), normals[i]).min(0.0);
        let projected = add_scaled(p, normals[i], -below);
        out = add_scaled(out, projected, barycentric[i]);
    }
    if out.iter().all(|c| c.is_finite()) {
        out
    } else {
        p
    }
}
