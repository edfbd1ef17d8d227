//! Small helpers on `[f64; 3]` and rigid transforms that the rig needs beyond
//! `geometry::vec3`.

use nalgebra::{Isometry3, Point3, Vector3};

pub(crate) use crate::geometry::vec3::{add_scaled, cross, dot, norm, normalized, sub};



pub(crate) fn point(iso: &Isometry3<f64>, p: [f64; 3]) -> [f64; 3] {
    let q = iso * Point3::from(p);
    [q.x, q.y, q.z]
}

pub(crate) fn vector(iso: &Isometry3<f64>, v: [f64; 3]) -> [f64; 3] {
    let q = iso.rotation * Vector3::from(v);
    [q.x, q.y, q.z]
}

pub(crate) fn inv_point(iso: &Isometry3<f64>, p: [f64; 3]) -> [f64; 3] {
    let q = iso.inverse_transform_point(&Point3::from(p));
    [q.x, q.y, q.z]
}

pub(crate) fn inv_vector(iso: &Isometry3<f64>, v: [f64; 3]) -> [f64; 3] {
    let q = iso.inverse_transform_vector(&Vector3::from(v));
    [q.x, q.y, q.z]
}

/// A rotation from orthonormal columns (x, y, z) and a translation.
pub(crate) fn frame(origin: [f64; 3], x: [f64; 3], y: [f64; 3], z: [f64; 3]) -> Isometry3<f64> {
    let m = nalgebra::Matrix3::from_columns(&[Vector3::from(x), Vector3::from(y), Vector3::from(z)]);
    let rot = nalgebra::Rotation3::from_matrix_unchecked(m);
    Isometry3::from_parts(nalgebra::Translation3::from(Vector3::from(origin)), nalgebra::UnitQuaternion::from_rotation_matrix(&rot))
}

// The deterministic hash behind textures and sub-pixel jitter.
pub(crate) use crate::hash::{splitmix64 as mix64, unit_from_hash as unit_from};

/// Sum of the channels: the scalar weight of a radiance (0 only where all are 0).
pub(crate) fn weight(rgb: [f64; 3]) -> f64 {
    rgb[0] + rgb[1] + rgb[2]
}

/// erf, Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7): enough for pixel-integrated PSF
/// weights, whose sums are renormalised where it matters.
pub(crate) fn erf(x: f64) -> f64 {
    let s = x.signum();
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let y = 1.0 - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t + 0.254_829_592) * t * (-x * x).exp();
    s * y
}

/// ∫ of a unit Gaussian (σ) from a to b.
pub(crate) fn gauss_mass(a: f64, b: f64, sigma: f64) -> f64 {
    let k = 1.0 / (sigma * std::f64::consts::SQRT_2);
    0.5 * (erf(b * k) - erf(a * k))
}
