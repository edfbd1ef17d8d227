//! Debevec's angular map ("light probe" format, www.pauldebevec.com/Probes): a square
//! picture whose centre looks straight forward, whose circumference is straight back,
//! and whose distance from the centre is proportional to the angle from forward.
//!
//! In the Debevec frame (debevec_frame.rs: +y up, forward −z, +x right), with picture
//! coordinates (a, b) ∈ [−1, 1]², a to the right and **b up** (a = 2s − 1, b = 1 − 2t for
//! image point s = x/width rightward, t = y/height downward), and r = √(a² + b²):
//! ```text
//! direction(a, b) = ( sin(πr) a/r,  sin(πr) b/r,  −cos(πr) )        (r ≤ 1; r = 0: (0, 0, −1))
//! (a, b) = (D_x, D_y) · r / √(D_x² + D_y²),   r = acos(−D_z) / π
//! ```
//! This is Debevec's published "r = (1/π) acos(D_z) / √(D_x² + D_y²)" with the forward
//! axis his text gives (−z: the centre is "straight forward" and (0, 0, −1) is rotated
//! to reach the other directions), hence acos(−D_z). Points with r > 1 (the corners
//! outside the disc) map to no direction. Straight back (r = 1) is the whole rim; its
//! inverse picks the rim point (a, b) = (1, 0).

use std::f64::consts::PI;

use super::debevec_frame::{debevec_from_probe, probe_from_debevec};

/// The probe-frame direction of image point (s, t); `None` outside the disc.
pub(crate) fn direction(s: f64, t: f64) -> Option<[f64; 3]> {
    let (a, b) = (2.0 * s - 1.0, 1.0 - 2.0 * t);
    let r = (a * a + b * b).sqrt();
    if r > 1.0 {
        return None;
    }
    let (sin_fwd, cos_fwd) = (PI * r).sin_cos();
    // sin(πr)/r → π at the centre; the direction there is forward whatever a, b are.
    let scale = if r > 0.0 { sin_fwd / r } else { PI };
    Some(probe_from_debevec([scale * a, scale * b, -cos_fwd]))
}

/// The image point (s, t) of probe-frame direction `d` (any length > 0).
pub(crate) fn image_point(d: [f64; 3]) -> (f64, f64) {
    let [x, y, z] = debevec_from_probe(d);
    let horizontal = (x * x + y * y).sqrt();
    // atan2 keeps its digits near forward and back, where acos(−z) would not.
    let r = horizontal.atan2(-z) / PI;
    let (a, b) = if horizontal > 0.0 { (r * x / horizontal, r * y / horizontal) } else { (r, 0.0) };
    ((a + 1.0) / 2.0, (1.0 - b) / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn landmarks_are_where_the_note_says() {
        // Centre: forward = probe +x. Top middle (b = 1, r = 1): straight back. Half way
        // up (b = 0.5): 90° from forward toward up = probe zenith. Half way right: −y.
        assert!(close(direction(0.5, 0.5).expect("in"), [1.0, 0.0, 0.0]));
        assert!(close(direction(0.5, 0.25).expect("in"), [0.0, 0.0, 1.0]));
        assert!(close(direction(0.5, 0.75).expect("in"), [0.0, 0.0, -1.0]));
        assert!(close(direction(0.75, 0.5).expect("in"), [0.0, -1.0, 0.0]));
        assert!(close(direction(0.25, 0.5).expect("in"), [0.0, 1.0, 0.0]));
        assert!(close(direction(0.5, 0.0).expect("rim"), [-1.0, 0.0, 0.0]));
        assert_eq!(direction(0.0, 0.0), None, "corner outside the disc");
    }

    #[test]
    fn image_point_inverts_direction_inside_the_disc() {
        for i in 0..41 {
            for j in 0..41 {
                let (s, t) = (i as f64 / 40.0, j as f64 / 40.0);
                let Some(d) = direction(s, t) else { continue };
                let r = ((2.0 * s - 1.0f64).powi(2) + (1.0 - 2.0 * t).powi(2)).sqrt();
                if r > 0.999 {
                    continue; // the rim is one direction
                }
                let (s2, t2) = image_point(d);
                assert!((s2 - s).abs() < 1e-12 && (t2 - t).abs() < 1e-12, "({s},{t}) -> ({s2},{t2})");
            }
        }
        assert_eq!(image_point([-1.0, 0.0, 0.0]), (1.0, 0.5));
    }
}
