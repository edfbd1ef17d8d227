//! The lat-long convention (vilcap-scene probe/convention.rs) in f32, written exactly
//! as the shader writes it.

use std::f32::consts::PI;

/// `(u, v)` of a unit direction in the probe frame: `u = (atan2(y, x) + π) / 2π` wrapped
/// into [0, 1), `v = atan2(√(x² + y²), z) / π`.
pub fn latlong_uv_f32(d: [f32; 3]) -> (f32, f32) {
    let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let theta = horizontal.atan2(d[2]);
    let phi = d[1].atan2(d[0]);
    let mut u = (phi + PI) * (0.5 / PI);
    if u >= 1.0 {
        u -= 1.0;
    }
    (u, theta * (1.0 / PI))
}

/// The exact solid angle of one texel in `row` of a `width × height` lat-long image:
/// `(2π / w)(cos θ₀ − cos θ₁)`.
pub fn row_solid_angle_sr_f32(row: u32, width: u32, height: u32) -> f32 {
    let t0 = PI * row as f32 / height as f32;
    let t1 = PI * (row + 1) as f32 / height as f32;
    (2.0 * PI / width as f32) * (t0.cos() - t1.cos())
}
