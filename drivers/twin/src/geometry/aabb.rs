//! Axis-aligned boxes, shared by the object's BVH and the ground truth's occluder BVH.

/// Slab test: does the ray enter the box within (t_min, t_max)? An axis the ray runs
/// parallel to is tested by position (0 · ∞ would be NaN for an origin on a face, and
/// rays through vertices along an axis are common in tests and calibration targets).
/// The exit distance gets a relative slack of 1e-12 so that rounding cannot drop a ray
/// that grazes a face of the box through a triangle edge lying in it.
pub(crate) fn ray_hits_aabb(min_m: &[f64; 3], max_m: &[f64; 3], origin: [f64; 3], inv_dir: [f64; 3], t_min: f64, t_max: f64) -> bool {
    let (mut lo, mut hi) = (t_min, t_max);
    for k in 0..3 {
        if inv_dir[k].is_infinite() {
            if origin[k] < min_m[k] || origin[k] > max_m[k] {
                return false;
            }
            continue;
        }
        let t0 = (min_m[k] - origin[k]) * inv_dir[k];
        let t1 = (max_m[k] - origin[k]) * inv_dir[k];
        lo = lo.max(t0.min(t1));
        hi = hi.min(t0.max(t1));
    }
    lo <= hi + 1e-12 * hi.abs().max(lo.abs())
}

/// The bounds of the triangles `ids` (corners in metres).
pub(crate) fn triangle_bounds(corners: &[[[f64; 3]; 3]], ids: &[u32]) -> ([f64; 3], [f64; 3]) {
    let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &t in ids {
        for p in &corners[t as usize] {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
    }
    (min, max)
}
