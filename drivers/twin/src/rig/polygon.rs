//! Convex polygons in 2-D: clipping against axis-aligned rectangles (Sutherland–
//! Hodgman), area and centroid (shoelace). Used for the footprints of projector pixels
//! on a panel and for the area overlap of a mirror footprint with projector pixels.

/// Clips a convex polygon to `lo ≤ p ≤ hi` (both axes).
pub(crate) fn clip_to_rect(poly: &[[f64; 2]], lo: [f64; 2], hi: [f64; 2]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = poly.to_vec();
    // (axis, bound, keep-below)
    for (axis, bound, below) in [(0, lo[0], false), (0, hi[0], true), (1, lo[1], false), (1, hi[1], true)] {
        if out.is_empty() {
            break;
        }
        let inside = |p: &[f64; 2]| if below { p[axis] <= bound } else { p[axis] >= bound };
        let input = std::mem::take(&mut out);
        for i in 0..input.len() {
            let (a, b) = (input[i], input[(i + 1) % input.len()]);
            let (ia, ib) = (inside(&a), inside(&b));
            if ia {
                out.push(a);
            }
            if ia != ib {
                let t = (bound - a[axis]) / (b[axis] - a[axis]);
                out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
    }
    out
}

/// Signed area and centroid (the centroid is `None` for a degenerate polygon).
pub(crate) fn area_centroid(poly: &[[f64; 2]]) -> (f64, Option<[f64; 2]>) {
    if poly.len() < 3 {
        return (0.0, None);
    }
    // About the first vertex, for precision when coordinates are large.
    let o = poly[0];
    let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 1..poly.len() - 1 {
        let (p, q) = ([poly[i][0] - o[0], poly[i][1] - o[1]], [poly[i + 1][0] - o[0], poly[i + 1][1] - o[1]]);
        let c = p[0] * q[1] - q[0] * p[1];
        a2 += c;
        cx += c * (p[0] + q[0]);
        cy += c * (p[1] + q[1]);
    }
    let area = 0.5 * a2;
    if a2 == 0.0 {
        return (0.0, None);
    }
    (area, Some([o[0] + cx / (3.0 * a2), o[1] + cy / (3.0 * a2)]))
}
