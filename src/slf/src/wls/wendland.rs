//! Wendland's compactly supported C² function, `φ(r) = (1 − r)⁴ (4r + 1)` for `r < 1`,
//! zero beyond: smooth, positive definite in 2-D, and zero outside the support, so a
//! sample touches only the centres near it.

pub fn wendland_c2(distance: f64, support: f64) -> f64 {
    let r = distance / support;
    // NaN (a zero support) counts as outside.
    if r.is_nan() || r >= 1.0 {
        return 0.0;
    }
    let one_minus = 1.0 - r;
    one_minus.powi(4) * (4.0 * r + 1.0)
}
