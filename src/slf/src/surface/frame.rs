//! A surface point's local frame: z along the normal, x and y a tangent basis that is a
//! continuous function of the normal away from one direction (Frisvad's construction as
//! corrected by Duff et al. 2017, "Building an orthonormal basis, revisited"). The SLF
//! only needs the frame to be the same every time a point is seen, which any fixed
//! function of the normal gives; UV-aligned tangents are not needed for vertex fields.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    pub tangent: [f64; 3],
    pub bitangent: [f64; 3],
    pub normal: [f64; 3],
}

impl LocalFrame {
    /// The frame of a normal; `None` unless it is finite and non-zero.
    pub fn from_normal(normal: [f64; 3]) -> Option<LocalFrame> {
        let len = dot(normal, normal).sqrt();
        if !(len.is_finite() && len > 1e-12) {
            return None;
        }
        let n = normal.map(|v| v / len);
        let sign = 1f64.copysign(n[2]);
        let a = -1.0 / (sign + n[2]);
        let b = n[0] * n[1] * a;
        let tangent = [1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]];
        let bitangent = [b, sign + n[1] * n[1] * a, -n[1]];
        Some(LocalFrame { tangent, bitangent, normal: n })
    }

    /// A world direction in this frame (not normalised: pass a unit vector for a unit
    /// result).
    pub fn to_local(&self, world: [f64; 3]) -> [f64; 3] {
        [dot(world, self.tangent), dot(world, self.bitangent), dot(world, self.normal)]
    }

    /// The unit direction from `point_m` toward `eye_m` in this frame; `None` when the
    /// two coincide.
    pub fn view_direction(&self, point_m: [f64; 3], eye_m: [f64; 3]) -> Option<[f64; 3]> {
        let d = [eye_m[0] - point_m[0], eye_m[1] - point_m[1], eye_m[2] - point_m[2]];
        let len = dot(d, d).sqrt();
        (len.is_finite() && len > 1e-12).then(|| self.to_local(d.map(|v| v / len)))
    }
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
