//! Orientations from the file's words. Every rotation here is `world_from_local` (its
//! columns are the local axes in the parent frame).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// A body looking along `forward` with `up` roughly up, in the OpenCV camera
/// convention: local +z = forward, +x = right, +y = down.
///
/// ```text
/// z = f/|f|,   x = (f × u)/|f × u|,   y = z × x
/// ```
///
/// `None` when either is zero or non-finite, or they are parallel.
pub fn rotation_from_forward_up(forward: [f64; 3], up: [f64; 3]) -> Option<Rotation3<f64>> {
    let f = Vector3::from(forward);
    let u = Vector3::from(up);
    let z = f.try_normalize(1e-12)?;
    let x = f.cross(&u).try_normalize(1e-9 * u.norm().max(1e-300))?;
    let y = z.cross(&x);
    finite(Matrix3::from_columns(&[x, y, z]))
}

/// Extrinsic rotations about the parent's x, then y, then z axes, in degrees:
///
/// ```text
/// R = R_z(c) · R_y(b) · R_x(a)     for rotation_xyz_deg = [a, b, c]
/// ```
pub fn rotation_from_xyz_deg(rotation_xyz_deg: [f64; 3]) -> Rotation3<f64> {
    let [a, b, c] = rotation_xyz_deg.map(f64::to_radians);
    Rotation3::from_axis_angle(&Vector3::z_axis(), c)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), b)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), a)
}

/// A surface facing along `normal` with `up` roughly up: local +z = normal, +y = up
/// (made perpendicular), +x = y × z (to the right, seen from where the normal points).
///
/// ```text
/// z = n/|n|,   x = (u × n)/|u × n|,   y = z × x
/// ```
pub fn rotation_from_normal_up(normal: [f64; 3], up: [f64; 3]) -> Option<Rotation3<f64>> {
    let n = Vector3::from(normal);
    let u = Vector3::from(up);
    let z = n.try_normalize(1e-12)?;
    let x = u.cross(&n).try_normalize(1e-9 * n.norm().max(1e-300))?;
    let y = z.cross(&x);
    finite(Matrix3::from_columns(&[x, y, z]))
}

fn finite(m: Matrix3<f64>) -> Option<Rotation3<f64>> {
    m.iter().all(|v| v.is_finite()).then(|| Rotation3::from_matrix_unchecked(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_axes() {
        // Looking along +y with +z up: right is +x, down is −z.
        let r = rotation_from_forward_up([0.0, 2.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
        assert!((r * Vector3::x() - Vector3::x()).norm() < 1e-15);
        assert!((r * Vector3::y() + Vector3::z()).norm() < 1e-15);
        // A screen at +y facing −y (toward the origin) with +z up: +x to the right.
        let s = rotation_from_normal_up([0.0, -1.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
        assert!((s * Vector3::x() - Vector3::x()).norm() < 1e-15);
        assert!((s * Vector3::y() - Vector3::z()).norm() < 1e-15);
        assert!(rotation_from_forward_up([0.0, 0.0, 1.0], [0.0, 0.0, 3.0]).is_none());
        assert!(rotation_from_normal_up([0.0; 3], [0.0, 0.0, 1.0]).is_none());
        let e = rotation_from_xyz_deg([90.0, 0.0, 90.0]);
        // x-rotation first takes +y to +z; z-rotation then leaves +z.
        assert!((e * Vector3::y() - Vector3::z()).norm() < 1e-15);
        assert!((e * Vector3::x() - Vector3::y()).norm() < 1e-15);
    }
}
