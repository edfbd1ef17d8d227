//! Preview's visibility: one orthographic depth map of the object per light cell,
//! looked up instead of tracing a shadow ray.
//!
//! Map j looks along −ω_j (ω_j the cell's mean direction, toward the light) with an
//! orthonormal frame (e1, e2, ω_j) centred on the mesh's bounding sphere (centre c,
//! radius R), `N × N` texels over the sphere's shadow, texel k's centre at
//!
//! ```text
//! u = (p − c)·e1 / τ + R/τ − 1/2 = k,     τ = 2R / N  (the texel, metres)
//! ```
//!
//! and each texel holds the largest depth z = (p − c)·ω_j of the mesh at its centre
//! (the surface nearest the light; −∞ where the object is not). A point q with
//! geometric normal n_g is lit from ω_j at a texel when that texel's depth is not above
//! q's own plane there by more than a bias (receiver-plane depth, so a tilted receiver
//! does not shadow itself):
//!
//! ```text
//! z_recv(k, l) = z_q − τ (n_g·e1 (k − u_q) + n_g·e2 (l − v_q)) / μ,   μ = max(n_g·ω, μ_min)
//! lit(k, l)   ⇔  depth(k, l) ≤ z_recv(k, l) + b,   b = b_0 + s τ / μ  (metres)
//! V = bilinear weights of the 2 × 2 texels around (u_q, v_q) · lit
//! ```
//!
//! `b_0` covers rounding (f32 depths) and the terminator offset of the shadow origin;
//! `s τ / μ` covers a neighbouring facet up to `s` texels high (per texel of distance)
//! above the receiver's plane, seen at incidence μ. The 2 × 2 filter (PCF) turns the
//! map's half-texel quantisation of a shadow edge into a ramp one texel wide.
//!
//! Bright cells (the sun's texels) get finer maps than the sky's: a sun shadow edge is
//! sharp and carries half the light, a sky cell's edge is one of hundreds.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use vilcap_scene::mesh::Mesh;

use crate::geometry::vec3::{cross, dot, normalized, sub};

/// Texels per side of a bright cell's map (τ ≈ 0.17 mm for the 43 mm bench object).
pub(crate) const BRIGHT_MAP_TEXELS: usize = 512;
/// Texels per side of any other cell's map (τ ≈ 0.68 mm for the bench object).
pub(crate) const DIM_MAP_TEXELS: usize = 128;
/// μ_min of the module doc: incidence below it is taken as μ_min (bounded slope).
const MU_MIN: f32 = 0.1;
/// s of the module doc: facet height above the receiver plane per texel of distance
/// (the bench object's facets turn by about 0.06 rad; 0.15 leaves margin).
const SLOPE_BIAS: f32 = 0.15;
/// b_0 of the module doc as a fraction of R (4 µm for the bench object: above f32
/// rounding of depths, 5e-9 m, and the terminator offset of a 1.5 mm facet, 7 µm × μ).
const CONSTANT_BIAS_REL: f64 = 1e-4;

#[derive(Debug, Clone, Copy)]
struct Frame {
    e1: [f32; 3],
    e2: [f32; 3],
    w: [f32; 3],
    /// 1/τ, texels per metre.
    inv_texel_per_m: f32,
    /// R/τ − 1/2: adds to (p − c)·e / τ to give texel-centre coordinates.
    centre_offset_texels: f32,
    texel_m: f32,
    /// Texels per side; 0 = no map (every lookup lit).
    size: u32,
    /// Where the map starts in `ShadowMaps::depth_m`.
    offset: usize,
}

/// The maps of one render (module doc).
pub(crate) struct ShadowMaps {
    frames: Vec<Frame>,
    depth_m: Vec<f32>,
    centre_m: [f64; 3],
    constant_bias_m: f32,
}

impl ShadowMaps {
    /// One map per direction in `dirs` (unit, board frame), `BRIGHT_MAP_TEXELS` where
    /// `bright`, built on `threads` workers (the maps do not depend on the count).
    pub fn build(mesh: &Mesh, dirs: &[[f64; 3]], bright: &[bool], threads: usize) -> ShadowMaps {
        let (centre_m, radius_m) = bounding_sphere(mesh);
        let mut frames = Vec::with_capacity(dirs.len());
        let mut total = 0usize;
        for (j, &w) in dirs.iter().enumerate() {
            let size = if radius_m > 0.0 {
                if bright.get(j).copied().unwrap_or(false) {
                    BRIGHT_MAP_TEXELS
                } else {
                    DIM_MAP_TEXELS
                }
            } else {
                0
            };
            let (e1, e2) = basis(w);
            let texel_m = if size > 0 { 2.0 * radius_m / size as f64 } else { 1.0 };
            let f = |v: [f64; 3]| v.map(|x| x as f32);
            frames.push(Frame {
                e1: f(e1),
                e2: f(e2),
                w: f(w),
                inv_texel_per_m: (1.0 / texel_m) as f32,
                centre_offset_texels: (radius_m / texel_m - 0.5) as f32,
                texel_m: texel_m as f32,
                size: size as u32,
                offset: total,
            });
            total += size * size;
        }
        let mut depth_m = vec![f32::NEG_INFINITY; total];
        let mut slots = Vec::with_capacity(frames.len());
        let mut rest = depth_m.as_mut_slice();
        for frame in &frames {
            let (map, tail) = rest.split_at_mut((frame.size * frame.size) as usize);
            slots.push(Mutex::new(Some(map)));
            rest = tail;
        }
        let next = AtomicUsize::new(0);
        std::thread::scope(|scope| {
            for _ in 0..threads.clamp(1, frames.len().max(1)) {
                scope.spawn(|| {
                    let mut projected = Vec::new();
                    loop {
                        let j = next.fetch_add(1, Ordering::Relaxed);
                        let Some(slot) = slots.get(j) else { break };
                        // Each map is taken once; a poisoned lock leaves it empty (lit).
                        let Some(map) = slot.lock().ok().and_then(|mut s| s.take()) else { continue };
                        rasterise(mesh, centre_m, &frames[j], map, &mut projected);
                    }
                });
            }
        });
        drop(slots);
        ShadowMaps { frames, depth_m, centre_m, constant_bias_m: (CONSTANT_BIAS_REL * radius_m) as f32 }
    }

    /// c of the module doc: lookups take points relative to it.
    pub fn centre_m(&self) -> [f64; 3] {
        self.centre_m
    }

    /// V ∈ [0, 1] toward map `map`'s direction of the point `q` (metres from
    /// `centre_m`) with unit geometric normal `ng` (module doc).
    #[inline]
    pub fn visibility(&self, map: usize, q: [f32; 3], ng: [f32; 3]) -> f32 {
        let Some(f) = self.frames.get(map) else { return 1.0 };
        if f.size == 0 {
            return 1.0;
        }
        let d = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let u = d(q, f.e1) * f.inv_texel_per_m + f.centre_offset_texels;
        let v = d(q, f.e2) * f.inv_texel_per_m + f.centre_offset_texels;
        let z = d(q, f.w);
        let mu = d(ng, f.w).max(MU_MIN);
        let gu = -d(ng, f.e1) / mu * f.texel_m;
        let gv = -d(ng, f.e2) / mu * f.texel_m;
        let bias = self.constant_bias_m + SLOPE_BIAS * f.texel_m / mu;
        let (u0, v0) = (u.floor(), v.floor());
        let (fu, fv) = (u - u0, v - v0);
        let n = f.size as i64;
        let (i, j) = (u0 as i64, v0 as i64);
        let map_m = &self.depth_m[f.offset..f.offset + (f.size * f.size) as usize];
        let lit = |di: i64, dj: i64| -> f32 {
            let (k, l) = (i + di, j + dj);
            if k < 0 || l < 0 || k >= n || l >= n {
                return 1.0;
            }
            let stored = map_m[(l * n + k) as usize];
            let receiver = z + gu * (di as f32 - fu) + gv * (dj as f32 - fv) + bias;
            if stored > receiver {
                0.0
            } else {
                1.0
            }
        };
        let top = lit(0, 0) * (1.0 - fu) + lit(1, 0) * fu;
        let bottom = lit(0, 1) * (1.0 - fu) + lit(1, 1) * fu;
        top * (1.0 - fv) + bottom * fv
    }
}

/// The bounding box's centre and the largest distance of a vertex from it (with a
/// relative margin so that no vertex lands on the map's outer edge).
fn bounding_sphere(mesh: &Mesh) -> ([f64; 3], f64) {
    let Some(b) = mesh.bounding_box() else { return ([0.0; 3], 0.0) };
    let c = [0, 1, 2].map(|k| 0.5 * (b.min_m[k] + b.max_m[k]));
    let r = mesh.positions_m.iter().filter(|p| p.iter().all(|x| x.is_finite())).map(|&p| dot(sub(p, c), sub(p, c))).fold(0.0f64, f64::max).sqrt();
    (c, r * (1.0 + 1e-3))
}

/// e1, e2 with (e1, e2, w) right-handed orthonormal.
fn basis(w: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    // The axis least aligned with w keeps the cross product well conditioned.
    let helper = if w[0].abs() <= w[1].abs() && w[0].abs() <= w[2].abs() {
        [1.0, 0.0, 0.0]
    } else if w[1].abs() <= w[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let e1 = normalized(cross(helper, w)).unwrap_or([1.0, 0.0, 0.0]);
    (e1, cross(w, e1))
}

/// Writes into `map` the largest depth of any triangle at each texel centre (module
/// doc). Texel centres on a shared edge count for both triangles (a tolerance of 1e-6
/// in barycentric weight), so an edge leaves no hole that would leak light.
fn rasterise(mesh: &Mesh, centre_m: [f64; 3], frame: &Frame, map: &mut [f32], projected: &mut Vec<[f64; 3]>) {
    let n = frame.size as usize;
    if n == 0 {
        return;
    }
    let f64v = |v: [f32; 3]| v.map(f64::from);
    let (e1, e2, w) = (f64v(frame.e1), f64v(frame.e2), f64v(frame.w));
    let (inv, off) = (f64::from(frame.inv_texel_per_m), f64::from(frame.centre_offset_texels));
    projected.clear();
    projected.extend(mesh.positions_m.iter().map(|&p| {
        let q = sub(p, centre_m);
        [dot(q, e1) * inv + off, dot(q, e2) * inv + off, dot(q, w)]
    }));
    const EDGE_TOL: f64 = 1e-6;
    let last = (n - 1) as f64;
    for tri in &mesh.triangles {
        let (Some(&a), Some(&b), Some(&c)) = (projected.get(tri[0] as usize), projected.get(tri[1] as usize), projected.get(tri[2] as usize)) else {
            continue;
        };
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        // Seen edge-on: no area of its own, its neighbours cover the texels.
        if !(area.abs() > 1e-12) {
            continue;
        }
        let inv_area = 1.0 / area;
        let u_lo = a[0].min(b[0]).min(c[0]).ceil().max(0.0);
        let u_hi = a[0].max(b[0]).max(c[0]).floor().min(last);
        let v_lo = a[1].min(b[1]).min(c[1]).ceil().max(0.0);
        let v_hi = a[1].max(b[1]).max(c[1]).floor().min(last);
        if !(u_lo <= u_hi && v_lo <= v_hi) {
            continue;
        }
        // Barycentric weights as affine functions of the texel centre (x, y).
        let wa = |x: f64, y: f64| ((b[0] - x) * (c[1] - y) - (b[1] - y) * (c[0] - x)) * inv_area;
        let wb = |x: f64, y: f64| ((c[0] - x) * (a[1] - y) - (c[1] - y) * (a[0] - x)) * inv_area;
        let (ua, ub) = (wa(u_lo + 1.0, v_lo) - wa(u_lo, v_lo), wb(u_lo + 1.0, v_lo) - wb(u_lo, v_lo));
        for l in v_lo as usize..=v_hi as usize {
            let y = l as f64;
            let (mut ba, mut bb) = (wa(u_lo, y), wb(u_lo, y));
            let row = &mut map[l * n..(l + 1) * n];
            for cell in &mut row[u_lo as usize..=u_hi as usize] {
                let bc = 1.0 - ba - bb;
                if ba >= -EDGE_TOL && bb >= -EDGE_TOL && bc >= -EDGE_TOL {
                    let z = (ba * a[2] + bb * b[2] + bc * c[2]) as f32;
                    if z > *cell {
                        *cell = z;
                    }
                }
                ba += ua;
                bb += ub;
            }
        }
    }
}
