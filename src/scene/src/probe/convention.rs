//! THE lat-long convention of vilcap. Every part (the projector driver, the twin, the
//! SLF core, the exported scene) maps directions to probe texels through this file.
//!
//! Probe frame `P`: right-handed, **+z up** (the zenith), x and y horizontal.
//! - `θ` (polar, `theta_rad`) is the angle from +z: 0 at the zenith, π at the nadir.
//! - `φ` (azimuth, `phi_rad`) is measured from +x toward +y (counter-clockwise seen
//!   from above), in [−π, π) as `atan2(y, x)` gives it.
//! - `u = (φ + π) / 2π` ∈ [0, 1): **u = 0 is the −x direction**, u = 0.25 is −y,
//!   **u = 0.5 is +x** (the middle of the image looks along +x), u = 0.75 is +y.
//!   u grows with φ. The −x seam puts the wrap at the image border and the "front" (+x)
//!   in the middle, as is usual for panoramas; it is the pbrt-v3 mapping shifted by half
//!   a turn.
//! - `v = θ / π` ∈ [0, 1]: **v = 0 is the zenith (+z), the top row of the image**
//!   (EXR row 0), v = 1 the nadir.
//! - Texel (row, col) of a `width × height` image covers u ∈ [col/w, (col+1)/w),
//!   v ∈ [row/h, (row+1)/h); its centre is at ((col + 0.5)/w, (row + 0.5)/h).
//!
//! So `direction_from_uv(u, v) = (sinθ cosφ, sinθ sinφ, cosθ)` with θ = πv, φ = 2πu − π.
//!
//! Beware when exchanging files with other tools: seen from inside the sphere this
//! image is mirrored left–right (u grows counter-clockwise from above, i.e. toward the
//! viewer's left when looking at the image centre from the sphere's centre). Blender's
//! equirectangular world (u = 0.5 − φ/2π, also +z up, +x at the image centre) is this
//! image flipped left–right: a probe read from Blender must go through
//! [`super::LatLongProbe::flipped_u`] (and one written for Blender likewise).
//!
//! The texel solid angle is exact, not `sinθ ΔθΔφ`: `Δφ (cos θ₀ − cos θ₁)`, so the
//! texels of any image sum to 4π to rounding.

use std::f64::consts::PI;

/// The unit direction in the probe frame for lat-long coordinates (u, v). u wraps (any
/// real u is taken mod 1); v is clamped to [0, 1].
pub fn direction_from_uv(u: f64, v: f64) -> [f64; 3] {
    let phi_rad = 2.0 * PI * u - PI;
    let theta_rad = PI * v.clamp(0.0, 1.0);
    let (sin_t, cos_t) = theta_rad.sin_cos();
    let (sin_p, cos_p) = phi_rad.sin_cos();
    [sin_t * cos_p, sin_t * sin_p, cos_t]
}

/// The lat-long coordinates of a direction in the probe frame; the inverse of
/// [`direction_from_uv`]. The direction need not be unit length. u ∈ [0, 1), v ∈ [0, 1].
/// A zero or non-finite direction has no coordinates: `None`.
pub fn uv_from_direction(d: [f64; 3]) -> Option<(f64, f64)> {
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    // atan2 of the horizontal part and the height is accurate near the poles, where
    // acos(z) loses half its digits.
    let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let theta_rad = horizontal.atan2(d[2]);
    let phi_rad = d[1].atan2(d[0]);
    let mut u = (phi_rad + PI) / (2.0 * PI);
    // atan2 returns +π for y = +0, x < 0: that is u = 1, which is the seam u = 0.
    if u >= 1.0 {
        u -= 1.0;
    }
    Some((u, theta_rad / PI))
}

/// The (u, v) of the centre of texel (row, col).
pub fn texel_centre_uv(row: usize, col: usize, width: usize, height: usize) -> (f64, f64) {
    (
        (col as f64 + 0.5) / width as f64,
        (row as f64 + 0.5) / height as f64,
    )
}

/// The direction of the centre of texel (row, col).
pub fn texel_direction(row: usize, col: usize, width: usize, height: usize) -> [f64; 3] {
    let (u, v) = texel_centre_uv(row, col, width, height);
    direction_from_uv(u, v)
}

/// The solid angle of one texel of `row` (every texel of a row has the same), exact:
/// `(2π / width) · (cos θ₀ − cos θ₁)` with θ₀ = π row/h, θ₁ = π (row+1)/h.
/// Zero for an empty image or a row outside it.
pub fn texel_solid_angle_sr(row: usize, width: usize, height: usize) -> f64 {
    if width == 0 || height == 0 || row >= height {
        return 0.0;
    }
    let theta0_rad = PI * row as f64 / height as f64;
    let theta1_rad = PI * (row + 1) as f64 / height as f64;
    // cos a − cos b = 2 sin((a+b)/2) sin((b−a)/2): no cancellation near the poles.
    let band = 2.0 * ((theta0_rad + theta1_rad) / 2.0).sin() * ((theta1_rad - theta0_rad) / 2.0).sin();
    2.0 * PI / width as f64 * band
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() <= tol)
    }

    #[test]
    fn documented_directions_of_landmark_uvs() {
        let cases = [
            ((0.0, 0.5), [-1.0, 0.0, 0.0]),
            ((0.25, 0.5), [0.0, -1.0, 0.0]),
            ((0.5, 0.5), [1.0, 0.0, 0.0]),
            ((0.75, 0.5), [0.0, 1.0, 0.0]),
            ((0.3, 0.0), [0.0, 0.0, 1.0]),
            ((0.3, 1.0), [0.0, 0.0, -1.0]),
        ];
        for ((u, v), want) in cases {
            let got = direction_from_uv(u, v);
            assert!(close(got, want, 1e-15), "uv ({u}, {v}) gave {got:?}, doc says {want:?}");
        }
    }

    #[test]
    fn uv_from_direction_inverts_direction_from_uv() {
        for i in 0..37 {
            for j in 1..20 {
                let (u, v) = (i as f64 / 37.0, j as f64 / 20.0);
                let (u2, v2) = uv_from_direction(direction_from_uv(u, v)).expect("unit direction");
                // u and 1 − ε are the same place; compare on the circle.
                let du = (u2 - u).rem_euclid(1.0).min((u - u2).rem_euclid(1.0));
                assert!(du < 1e-14 && (v2 - v).abs() < 1e-14, "({u}, {v}) -> ({u2}, {v2})");
            }
        }
    }

    #[test]
    fn seam_maps_to_zero_not_one() {
        let (u, _) = uv_from_direction([-1.0, 0.0, 0.0]).expect("direction");
        assert_eq!(u, 0.0);
        let (u, _) = uv_from_direction([-1.0, -0.0, 0.0]).expect("direction");
        assert!((0.0..1.0).contains(&u), "u = {u}");
    }

    #[test]
    fn degenerate_directions_have_no_uv() {
        assert_eq!(uv_from_direction([0.0, 0.0, 0.0]), None);
        assert_eq!(uv_from_direction([f64::NAN, 0.0, 1.0]), None);
        assert_eq!(uv_from_direction([f64::INFINITY, 0.0, 1.0]), None);
    }

    #[test]
    fn solid_angles_sum_to_four_pi() {
        for (w, h) in [(2, 1), (8, 4), (512, 256), (1024, 512), (7, 3)] {
            let total: f64 = (0..h).map(|r| texel_solid_angle_sr(r, w, h) * w as f64).sum();
            assert!((total - 4.0 * PI).abs() < 1e-9, "{w}x{h}: {total}");
        }
        assert_eq!(texel_solid_angle_sr(4, 8, 4), 0.0);
        assert_eq!(texel_solid_angle_sr(0, 0, 4), 0.0);
    }

    #[test]
    fn solid_angle_is_largest_at_the_equator() {
        let (w, h) = (16, 8);
        let polar = texel_solid_angle_sr(0, w, h);
        let equator = texel_solid_angle_sr(3, w, h);
        assert!(equator > 4.0 * polar, "{polar} vs {equator}");
        // Symmetric about the equator.
        assert!((texel_solid_angle_sr(0, w, h) - texel_solid_angle_sr(7, w, h)).abs() < 1e-15);
    }
}
