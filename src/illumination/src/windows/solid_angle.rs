//! Exact solid angles and form factors of planar polygons seen from a point.
//!
//! Triangle (Van Oosterom & Strackee, 1983), with `a, b, c` the vertices less the eye:
//!
//! ```text
//! tan(Ω/2) = a·(b × c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|)
//! ```
//!
//! signed (positive when a → b → c turns counter-clockwise seen from the eye); a planar
//! polygon is the signed sum over a fan from its first vertex, which holds for any simple
//! polygon because the solid angle is an integral over the plane's area.
//!
//! Form factor from a point with normal `n` to a polygon wholly above its tangent plane
//! (Lambert): `F = |Σ_i γ_i n·u_i| / 2π`, `γ_i` the angle between the rays to vertices
//! `i` and `i+1`, `u_i` the unit normal of their plane; `F = (1/π)∫ cos θ dω`.

use nalgebra::{Point3, Vector3};

/// Signed solid angle of triangle `a, b, c` seen from `eye` (module doc).
pub fn triangle_solid_angle_sr(eye: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> f64 {
    let (ra, rb, rc) = (a - eye, b - eye, c - eye);
    let (la, lb, lc) = (ra.norm(), rb.norm(), rc.norm());
    let numerator = ra.dot(&rb.cross(&rc));
    let denominator = la * lb * lc + ra.dot(&rb) * lc + ra.dot(&rc) * lb + rb.dot(&rc) * la;
    2.0 * numerator.atan2(denominator)
}

/// Solid angle (unsigned) of a simple planar polygon seen from `eye`; 0 for fewer than
/// three vertices.
pub fn polygon_solid_angle_sr(eye: &Point3<f64>, vertices: &[Point3<f64>]) -> f64 {
    if vertices.len() < 3 {
        return 0.0;
    }
    let fan: f64 = vertices.windows(2).skip(1).map(|w| triangle_solid_angle_sr(eye, &vertices[0], &w[0], &w[1])).sum();
    fan.abs()
}

/// A `width_m × height_m` rectangle seen from `distance_m` along its centre's normal:
/// `4 asin(ab / √((a² + 4D²)(b² + 4D²)))`.
pub fn centred_rectangle_solid_angle_sr(width_m: f64, height_m: f64, distance_m: f64) -> f64 {
    let (a, b, d2) = (width_m, height_m, distance_m * distance_m);
    4.0 * (a * b / ((a * a + 4.0 * d2) * (b * b + 4.0 * d2)).sqrt()).asin()
}

/// Point-to-polygon form factor `(1/π)∫ cos θ dω` (module doc), for a polygon wholly
/// on the side of the tangent plane that `normal` points to.
pub fn polygon_form_factor(point: &Point3<f64>, normal: &Vector3<f64>, vertices: &[Point3<f64>]) -> f64 {
    let n = normal.normalize();
    let count = vertices.len();
    if count < 3 {
        return 0.0;
    }
    let sum: f64 = (0..count)
        .map(|i| {
            let a = (vertices[i] - point).normalize();
            let b = (vertices[(i + 1) % count] - point).normalize();
            let gamma = a.dot(&b).clamp(-1.0, 1.0).acos();
            match a.cross(&b).try_normalize(1e-15) {
                Some(u) => gamma * n.dot(&u),
                None => 0.0,
            }
        })
        .sum();
    sum.abs() / (2.0 * std::f64::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rectangle(x0: f64, x1: f64, z0: f64, z1: f64, y: f64) -> Vec<Point3<f64>> {
        vec![Point3::new(x0, y, z0), Point3::new(x1, y, z0), Point3::new(x1, y, z1), Point3::new(x0, y, z1)]
    }

    /// A rectangle `a × b` with a corner at the foot of the normal through the eye, at
    /// distance `d`: `atan(ab / (d √(a² + b² + d²)))` (an independent closed form).
    fn corner_rectangle_sr(a: f64, b: f64, d: f64) -> f64 {
        (a * b / (d * (a * a + b * b + d * d).sqrt())).atan()
    }

    #[test]
    fn the_centred_screen_at_one_metre_is_0_8695_sr_both_ways() {
        let closed = centred_rectangle_solid_angle_sr(1.22, 0.91, 1.0);
        assert!((closed - 0.8695).abs() < 5e-5, "{closed}");
        let vos = polygon_solid_angle_sr(&Point3::origin(), &rectangle(-0.61, 0.61, -0.455, 0.455, 1.0));
        assert!((vos - closed).abs() < 1e-12, "{vos} vs {closed}");
        // The design note's other distances.
        for (d, want) in [(0.7, 1.46), (0.5, 2.19)] {
            assert!((centred_rectangle_solid_angle_sr(1.22, 0.91, d) - want).abs() < 0.005, "at {d} m");
        }
    }

    #[test]
    fn an_off_centre_rectangle_matches_inclusion_exclusion_of_corner_rectangles() {
        // x in [0.2, 0.9], z in [0.1, 0.5] at y = 0.8: four corner rectangles.
        let d = 0.8;
        let want = corner_rectangle_sr(0.9, 0.5, d) - corner_rectangle_sr(0.2, 0.5, d) - corner_rectangle_sr(0.9, 0.1, d)
            + corner_rectangle_sr(0.2, 0.1, d);
        let got = polygon_solid_angle_sr(&Point3::origin(), &rectangle(0.2, 0.9, 0.1, 0.5, d));
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        // Winding does not matter.
        let mut reversed = rectangle(0.2, 0.9, 0.1, 0.5, d);
        reversed.reverse();
        assert!((polygon_solid_angle_sr(&Point3::origin(), &reversed) - want).abs() < 1e-12);
    }

    #[test]
    fn a_closed_cube_seen_from_inside_is_the_whole_sphere() {
        let eye = Point3::new(0.1, -0.2, 0.3);
        let c = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
        let faces = [
            vec![c(-1., -1., -1.), c(1., -1., -1.), c(1., 1., -1.), c(-1., 1., -1.)],
            vec![c(-1., -1., 1.), c(1., -1., 1.), c(1., 1., 1.), c(-1., 1., 1.)],
            vec![c(-1., -1., -1.), c(1., -1., -1.), c(1., -1., 1.), c(-1., -1., 1.)],
            vec![c(-1., 1., -1.), c(1., 1., -1.), c(1., 1., 1.), c(-1., 1., 1.)],
            vec![c(-1., -1., -1.), c(-1., 1., -1.), c(-1., 1., 1.), c(-1., -1., 1.)],
            vec![c(1., -1., -1.), c(1., 1., -1.), c(1., 1., 1.), c(1., -1., 1.)],
        ];
        let total: f64 = faces.iter().map(|f| polygon_solid_angle_sr(&eye, f)).sum();
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-10, "{total}");
    }

    #[test]
    fn the_form_factor_of_a_parallel_rectangle_matches_the_corner_formula() {
        // Element under a corner of an a × b rectangle at height c, facing it:
        // F = (1/2π)[X/√(1+X²) atan(Y/√(1+X²)) + Y/√(1+Y²) atan(X/√(1+Y²))], X = a/c, Y = b/c.
        let corner = |a: f64, b: f64, c: f64| {
            let (x, y) = (a / c, b / c);
            let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
            (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * std::f64::consts::PI)
        };
        let want = 4.0 * corner(0.61, 0.455, 1.0);
        let got = polygon_form_factor(&Point3::origin(), &Vector3::y(), &rectangle(-0.61, 0.61, -0.455, 0.455, 1.0));
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        // A tilted normal sees less of it.
        let tilted = polygon_form_factor(&Point3::origin(), &Vector3::new(0.0, 1.0, 1.0), &rectangle(-0.61, 0.61, -0.455, 0.455, 1.0));
        assert!(tilted < got && tilted > 0.5 * got, "{tilted}");
    }
}
