//! The hemisphere ↔ unit disk map: Lambert's azimuthal equal-area projection scaled to
//! the unit disk, `r = √(1 − cos θ)` at the azimuth φ, in the surface point's local
//! frame (z the normal). Equal areas of disk are equal solid angles (a cap of θ has
//! solid angle 2π(1 − cos θ) and disk area π r²).

pub fn disk_from_direction(local: [f64; 3]) -> Option<[f64; 2]> {
    let [x, y, z] = local;
    let n = (x * x + y * y + z * z).sqrt();
    if !(n.is_finite() && (n - 1.0).abs() < 1e-6 && z >= -1e-12) {
        return None;
    }
    let r = (1.0 - z.clamp(0.0, 1.0)).sqrt();
    let phi = y.atan2(x);
    Some([r * phi.cos(), r * phi.sin()])
}

pub fn direction_from_disk(p: [f64; 2]) -> [f64; 3] {
    let r2 = (p[0] * p[0] + p[1] * p[1]).min(1.0);
    let z = 1.0 - r2;
    let s = (1.0 - z * z).max(0.0).sqrt();
    let r = r2.sqrt();
    if r == 0.0 {
        return [0.0, 0.0, 1.0];
    }
    [s * p[0] / r, s * p[1] / r, z]
}
