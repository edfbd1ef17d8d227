//! The mirror ray: a camera ray meets the sphere, reflects (`d − 2(d·n)n`,
//! image-formation.md "Rays") and the reflected line meets the screen plane.

use nalgebra::{Point3, Vector3};

/// The nearer hit of the ray `origin + t d` (unit `d`, t > 0) with the sphere, and the
/// outward normal there.
pub(crate) fn hit_sphere(origin: &Point3<f64>, d: &Vector3<f64>, centre: &Point3<f64>, radius_m: f64) -> Option<(Point3<f64>, Vector3<f64>)> {
    let oc = origin - centre;
    let b = oc.dot(d);
    let c = oc.norm_squared() - radius_m * radius_m;
    let disc = b * b - c;
    if !(disc >= 0.0) {
        return None;
    }
    let t = -b - disc.sqrt();
    if !(t > 0.0) {
        return None;
    }
    let x = origin + d * t;
    Some((x, (x - centre) / radius_m))
}

pub(crate) fn reflect(d: &Vector3<f64>, n: &Vector3<f64>) -> Vector3<f64> {
    d - n * (2.0 * d.dot(n))
}

/// Where the line `origin + t r` (t > 0) meets the plane through `point` with normal `normal`.
pub(crate) fn hit_plane(origin: &Point3<f64>, r: &Vector3<f64>, point: &Point3<f64>, normal: &Vector3<f64>) -> Option<Point3<f64>> {
    let den = r.dot(normal);
    if !(den.abs() > 1e-12) {
        return None;
    }
    let t = (point - origin).dot(normal) / den;
    (t > 0.0).then(|| origin + r * t)
}
