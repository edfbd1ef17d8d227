//! Projection of the vertices and the depth buffer of the mesh's triangles.

use super::PinholeCamera;
use crate::surface::SurfaceGeometry;

/// A vertex in the image: pixel coordinates and depth (camera z, metres).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Projected {
    pub u: f64,
    pub v: f64,
    pub z: f64,
    /// `1 / z`.
    pub iz: f64,
}

pub(super) fn project(geometry: &SurfaceGeometry, camera: &PinholeCamera, out: &mut Vec<Projected>) {
    let k = camera.intrinsics;
    let t = &camera.camera_from_object;
    out.clear();
    out.extend(geometry.positions_m.iter().map(|p| {
        let c = t.apply(*p);
        let iz = 1.0 / c[2];
        Projected { u: k.fx * c[0] * iz + k.cx, v: k.fy * c[1] * iz + k.cy, z: c[2], iz }
    }));
}

/// The nearest surface's `1/z` at every pixel centre (0 where no triangle covers it),
/// `1/z` interpolated linearly in the image (exact under perspective). Both windings
/// count: a surface seen from behind still hides what lies behind it.
pub(super) fn depth_buffer(projected: &[Projected], triangles: &[[u32; 3]], width: usize, height: usize, inv_depth: &mut Vec<f32>) {
    inv_depth.clear();
    inv_depth.resize(width * height, 0.0);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
    // Bands of rows, one per thread; each walks every triangle and draws its rows.
    let rows_per_band = height.div_ceil(threads.max(1)).max(1);
    if threads <= 1 || height < 64 || triangles.len() < 1024 {
        draw(projected, triangles, width, 0, height, inv_depth);
        return;
    }
    std::thread::scope(|s| {
        for (band, chunk) in inv_depth.chunks_mut(rows_per_band * width).enumerate() {
            let y0 = band * rows_per_band;
            let rows = chunk.len() / width;
            s.spawn(move || draw(projected, triangles, width, y0, rows, chunk));
        }
    });
}

/// Draw rows `y0 .. y0 + rows` into `band` (those rows only).
fn draw(projected: &[Projected], triangles: &[[u32; 3]], width: usize, y0: usize, rows: usize, band: &mut [f32]) {
    let (y_lo, y_hi) = (y0 as f64, (y0 + rows) as f64 - 1.0);
    let x_hi = width as f64 - 1.0;
    for t in triangles {
        let [a, b, c] = t.map(|i| projected[i as usize]);
        if !(a.z > 0.0 && b.z > 0.0 && c.z > 0.0) {
            continue;
        }
        let ymin = ceil(a.v.min(b.v).min(c.v)).max(y_lo);
        let ymax = floor(a.v.max(b.v).max(c.v)).min(y_hi);
        if !(ymin <= ymax) {
            continue;
        }
        let xmin = ceil(a.u.min(b.u).min(c.u)).max(0.0);
        let xmax = floor(a.u.max(b.u).max(c.u)).min(x_hi);
        if !(xmin <= xmax) {
            continue;
        }
        let area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
        if !(area.abs() > 1e-12) {
            continue;
        }
        let ia = 1.0 / area;
        // Barycentric weights as affine functions of the pixel: wₖ = ex x + ey y + e0.
        let edge = |p: Projected, q: Projected| {
            let (ex, ey) = (-(q.v - p.v) * ia, (q.u - p.u) * ia);
            (ex, ey, -(ex * p.u + ey * p.v))
        };
        let e = [edge(b, c), edge(c, a), edge(a, b)];
        let iz = [a.iz, b.iz, c.iz];
        // 1/z = Σ wₖ izₖ, affine too.
        let (zx, zy, z0) = (
            e[0].0 * iz[0] + e[1].0 * iz[1] + e[2].0 * iz[2],
            e[0].1 * iz[0] + e[1].1 * iz[1] + e[2].1 * iz[2],
            e[0].2 * iz[0] + e[1].2 * iz[1] + e[2].2 * iz[2],
        );
        const EPS: f64 = -1e-9;
        let (x0, x1) = (xmin as usize, xmax as usize);
        let x0f = x0 as f64;
        for y in ymin as usize..=ymax as usize {
            let yf = y as f64;
            let row = &mut band[(y - y0) * width..(y - y0 + 1) * width];
            // The edge functions and 1/z at the row's first pixel, stepped along it.
            let mut w = e.map(|(ex, ey, e0)| ex * x0f + ey * yf + e0);
            let mut d = zx * x0f + zy * yf + z0;
            for cell in &mut row[x0..=x1] {
                // Branch-free: most of a small triangle's box is outside it, unpredictably.
                let inside = (w[0] >= EPS) & (w[1] >= EPS) & (w[2] >= EPS);
                let d32 = if inside { d as f32 } else { 0.0 };
                *cell = cell.max(d32);
                for k in 0..3 {
                    w[k] += e[k].0;
                }
                d += zx;
            }
        }
    }
}

/// `f64::floor` without the libm call the baseline x86-64 target makes of it, for the
/// range that matters here (far outside the image the bounds are clamped anyway).
fn floor(x: f64) -> f64 {
    if !(x.abs() < 1e15) {
        return x.floor();
    }
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

fn ceil(x: f64) -> f64 {
    -floor(-x)
}
