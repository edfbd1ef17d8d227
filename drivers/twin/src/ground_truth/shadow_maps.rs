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
//! sharp and carries half the light, a sky cell's edge is one of hundreds. Bright cells
//! closer together than a fraction of a degree may share one fine map (preview.rs).
//!
//! Texels are stored in 4 × 4 tiles of one cache line each, so that the 2 × 2 lookups
//! of neighbouring pixels (which move across a map in any direction) share lines. For a
//! closed mesh with outward normals only triangles facing the light are drawn: where a
//! line from the light first meets the solid it enters it, through a face that faces
//! the light, so the others can never be the largest depth.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use vilcap_scene::mesh::Mesh;

use super::simd::{self, Arith};
use crate::geometry::vec3::{cross, dot, normalized, sub};

/// Texels per side of a bright cell's map (τ ≈ 0.17 mm for the 43 mm bench object).
pub(crate) const BRIGHT_MAP_TEXELS: usize = 512;
/// Texels per side of any other cell's map (τ ≈ 0.68 mm for the bench object).
pub(crate) const DIM_MAP_TEXELS: usize = 64;
/// μ_min of the module doc: incidence below it is taken as μ_min (bounded slope).
const MU_MIN: f32 = 0.1;
/// s of the module doc: facet height above the receiver plane per texel of distance
/// (the bench object's facets turn by about 0.06 rad; 0.15 leaves margin).
const SLOPE_BIAS: f32 = 0.15;
/// b_0 of the module doc as a fraction of R (4 µm for the bench object: above f32
/// rounding of depths, 5e-9 m, and the terminator offset of a 1.5 mm facet, 7 µm × μ).
const CONSTANT_BIAS_REL: f64 = 1e-4;

/// Texels per side of a storage tile (4 × 4 f32 = one 64-byte cache line).
const TILE: usize = 4;

#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Tile([f32; TILE * TILE]);

/// Where texel (k, l) of an `n × n` map lies in its tiles (n a multiple of TILE).
#[inline]
fn texel_index(k: usize, l: usize, n: usize) -> usize {
    ((l / TILE) * (n / TILE) + k / TILE) * (TILE * TILE) + (l % TILE) * TILE + k % TILE
}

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
    /// 2 × 2 filtered lookups (bright maps); otherwise the nearest texel.
    filtered: bool,
    /// Where the map starts in `ShadowMaps::tiles`.
    offset_tiles: usize,
}

/// The dim maps' frames by axis (they share size, texel and offset), for the
/// vectorised per-pixel pass.
#[derive(Default)]
struct DimFrames {
    e1: [Vec<f32>; 3],
    e2: [Vec<f32>; 3],
    w: [Vec<f32>; 3],
}

/// A pixel's per-cell lookup arrays for [`ShadowMaps::cell_visibility`].
#[cfg(test)]
#[derive(Default)]
pub(crate) struct DimScratch {
    index: Vec<i32>,
    /// Receiver depth (metres) where the texel is on the map, +∞ where it is not
    /// (so the comparison says lit).
    receiver_m: Vec<f32>,
}

/// The maps of one render (module doc).
pub(crate) struct ShadowMaps {
    /// Map j = cell j at `DIM_MAP_TEXELS`, then one `BRIGHT_MAP_TEXELS` map per bright
    /// cell.
    frames: Vec<Frame>,
    dim: DimFrames,
    /// Per cell, its fine map (0 = the first after the dim maps) if bright.
    bright_of: Vec<Option<usize>>,
    /// Every map's depths (metres, from the centre along its ω), tile by tile.
    tiles: Vec<Tile>,
    centre_m: [f64; 3],
    constant_bias_m: f32,
}

impl ShadowMaps {
    /// A `DIM_MAP_TEXELS` map per direction in `dirs` (unit, board frame) and a
    /// `BRIGHT_MAP_TEXELS` one per direction in `fine_dirs`, cell j taking fine map
    /// `fine_of_cell[j]` where given; built on `threads` workers (the maps do not depend
    /// on the count).
    pub fn build(mesh: &Mesh, dirs: &[[f64; 3]], fine_dirs: &[[f64; 3]], fine_of_cell: &[Option<usize>], threads: usize) -> ShadowMaps {
        let (centre_m, radius_m) = bounding_sphere(mesh);
        let cull_back_faces = mesh.signed_volume_m3() > 0.0 && mesh.is_closed_manifold();
        let mut frames = Vec::with_capacity(dirs.len());
        let mut total = 0usize;
        let mut dim = DimFrames::default();
        let wanted = dirs.iter().map(|&w| (w, DIM_MAP_TEXELS)).chain(fine_dirs.iter().map(|&w| (w, BRIGHT_MAP_TEXELS)));
        for (w, texels) in wanted {
            let size = if radius_m > 0.0 { texels } else { 0 };
            let (e1, e2) = basis(w);
            let texel_m = if size > 0 { 2.0 * radius_m / size as f64 } else { 1.0 };
            let f = |v: [f64; 3]| v.map(|x| x as f32);
            if texels == DIM_MAP_TEXELS && frames.len() < dirs.len() {
                for k in 0..3 {
                    dim.e1[k].push(e1[k] as f32);
                    dim.e2[k].push(e2[k] as f32);
                    dim.w[k].push(w[k] as f32);
                }
            }
            frames.push(Frame {
                e1: f(e1),
                e2: f(e2),
                w: f(w),
                inv_texel_per_m: (1.0 / texel_m) as f32,
                centre_offset_texels: (radius_m / texel_m - 0.5) as f32,
                texel_m: texel_m as f32,
                size: size as u32,
                filtered: texels == BRIGHT_MAP_TEXELS,
                offset_tiles: total,
            });
            total += (size / TILE) * (size / TILE);
        }
        let bright_of = (0..dirs.len()).map(|j| fine_of_cell.get(j).copied().flatten().filter(|&k| k < fine_dirs.len())).collect();
        let mut tiles = vec![Tile([f32::NEG_INFINITY; TILE * TILE]); total];
        let mut slots = Vec::with_capacity(frames.len());
        let mut rest = tiles.as_mut_slice();
        for frame in &frames {
            let side = frame.size as usize / TILE;
            let (map, tail) = rest.split_at_mut(side * side);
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
                        let Some(map) = slot.lock().ok().and_then(|mut s| s.take()) else {
                            continue;
                        };
                        rasterise(mesh, centre_m, &frames[j], cull_back_faces, map, &mut projected);
                    }
                });
            }
        });
        drop(slots);
        ShadowMaps { frames, dim, bright_of, tiles, centre_m, constant_bias_m: (CONSTANT_BIAS_REL * radius_m) as f32 }
    }

    /// c of the module doc: lookups take points relative to it.
    pub fn centre_m(&self) -> [f64; 3] {
        self.centre_m
    }

    /// The fine (filtered) map of cell `cell`, if it has one (an index into the
    /// `fine_dirs` of [`ShadowMaps::build`]).
    #[inline]
    pub fn bright_map(&self, cell: usize) -> Option<usize> {
        self.bright_of.get(cell).copied().flatten()
    }

    /// V ∈ [0, 1] from fine map `fine` (2 × 2 filtered) of the point `q` (metres from
    /// `centre_m`) with unit geometric normal `ng` (module doc).
    #[inline]
    pub fn fine_visibility(&self, fine: usize, q: [f32; 3], ng: [f32; 3]) -> f32 {
        self.visibility(self.dim.w[0].len() + fine, q, ng)
    }

    /// For the cells `range` (a run of the dim maps): the texel index of cell
    /// `range.start + j`'s nearest texel (`index[j]`) and the receiver depth there
    /// (`receiver_m[j]`, +∞ off the map, so that [`ShadowMaps::dim_lit`] says lit), for
    /// the point `q` (metres from `centre_m`) with unit geometric normal `ng`. One
    /// branch-free pass (the compiler vectorises it; simd.rs picks the widest
    /// instruction set).
    pub fn dim_texels(&self, q: [f32; 3], ng: [f32; 3], range: Range<usize>, index: &mut [i32], receiver_m: &mut [f32]) {
        let count = self.dim.w[0].len();
        let range = range.start.min(count)..range.end.min(count);
        let len = range.len().min(index.len()).min(receiver_m.len());
        let range = range.start..range.start + len;
        let (index, receiver_m) = (&mut index[..len], &mut receiver_m[..len]);
        let Some(first) = self.frames.first() else {
            receiver_m.fill(f32::INFINITY);
            index.fill(0);
            return;
        };
        if first.size == 0 {
            receiver_m.fill(f32::INFINITY);
            index.fill(0);
            return;
        }
        let d = &self.dim;
        let pass = DimPass {
            q,
            ng,
            inv: first.inv_texel_per_m,
            off: first.centre_offset_texels,
            texel_m: first.texel_m,
            constant_bias_m: self.constant_bias_m,
            first: range.start as i32,
            e1: [0, 1, 2].map(|k| &d.e1[k][range.clone()]),
            e2: [0, 1, 2].map(|k| &d.e2[k][range.clone()]),
            w: [0, 1, 2].map(|k| &d.w[k][range.clone()]),
        };
        dim_texels_pass(&pass, index, receiver_m);
    }

    /// Whether the dim-map texel `index` (from [`ShadowMaps::dim_texels`]) is not above
    /// `receiver_m`: V ∈ {0, 1} by the nearest texel (a sky cell's shadow edge is one of
    /// hundreds, so its half-texel quantisation averages out).
    #[inline]
    pub fn dim_lit(&self, index: i32, receiver_m: f32) -> bool {
        let t = index as usize;
        let depth = self.tiles.get(t / (TILE * TILE)).map_or(f32::NEG_INFINITY, |tile| tile.0[t % (TILE * TILE)]);
        !(depth > receiver_m)
    }

    /// V_j of every cell j (`out[j]`): the dim map's nearest texel, or for a bright cell
    /// with `weight[j]` ≠ 0 its fine map, 2 × 2 filtered (the per-pixel passes of
    /// preview.rs use the pieces, [`ShadowMaps::dim_texels`] and the rest, directly).
    #[cfg(test)]
    pub fn cell_visibility(&self, q: [f32; 3], ng: [f32; 3], weight: &[f32], out: &mut Vec<f32>, scratch: &mut DimScratch) {
        let count = self.dim.w[0].len();
        let DimScratch { index, receiver_m } = scratch;
        index.resize(count, 0);
        receiver_m.resize(count, 0.0);
        self.dim_texels(q, ng, 0..count, index, receiver_m);
        out.clear();
        out.extend((0..count).map(|j| match self.bright_map(j) {
            Some(map) if weight.get(j).is_some_and(|&w| w != 0.0) => self.fine_visibility(map, q, ng),
            _ => f32::from(u8::from(self.dim_lit(index[j], receiver_m[j]))),
        }));
    }

    /// V ∈ [0, 1] toward map `map`'s direction of the point `q` (metres from
    /// `centre_m`) with unit geometric normal `ng` (module doc).
    #[inline]
    fn visibility(&self, map: usize, q: [f32; 3], ng: [f32; 3]) -> f32 {
        let Some(f) = self.frames.get(map) else {
            return 1.0;
        };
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
        let n = f.size as usize;
        let map = &self.tiles[f.offset_tiles..f.offset_tiles + (n / TILE).pow(2)];
        let last = (n - 1) as f32;
        // Texel (k, l)'s depth, clamped onto the map, and whether (k, l) was on it:
        // branch-free, since lit and shadowed taps mix unpredictably.
        let stored = |k: f32, l: f32| -> (f32, bool) {
            let inside = k >= 0.0 && l >= 0.0 && k <= last && l <= last;
            let t = texel_index(k.clamp(0.0, last) as usize, l.clamp(0.0, last) as usize, n);
            (map[t / (TILE * TILE)].0[t % (TILE * TILE)], inside)
        };
        if !f.filtered {
            // The nearest texel: a sky cell's edge is one of hundreds, so its half-texel
            // quantisation averages out; one load instead of four. Rounding by
            // truncation (no libm call) is exact for u + 1/2 ≥ 0, and below that the
            // point is off the map.
            let (kf, lf) = ((u + 0.5).max(-1.0) as i32 as f32, (v + 0.5).max(-1.0) as i32 as f32);
            let (kf, lf) = (if u + 0.5 < 0.0 { -1.0 } else { kf }, if v + 0.5 < 0.0 { -1.0 } else { lf });
            let receiver = z + gu * (kf - u) + gv * (lf - v) + bias;
            let (depth, inside) = stored(kf, lf);
            return if inside && depth > receiver { 0.0 } else { 1.0 };
        }
        // floor by truncation (no libm call): u + 1 ≥ 0 for every texel a tap can use.
        let (uu, vv) = ((u + 1.0).max(0.0), (v + 1.0).max(0.0));
        let (i, j) = ((uu as i32 - 1) as f32, (vv as i32 - 1) as f32);
        let (fu, fv) = ((u - i).clamp(0.0, 1.0), (v - j).clamp(0.0, 1.0));
        let lit = |di: f32, dj: f32| -> f32 {
            let receiver = z + gu * (di - fu) + gv * (dj - fv) + bias;
            let (depth, inside) = stored(i + di, j + dj);
            if inside && depth > receiver {
                0.0
            } else {
                1.0
            }
        };
        let top = lit(0.0, 0.0) * (1.0 - fu) + lit(1.0, 0.0) * fu;
        let bottom = lit(0.0, 1.0) * (1.0 - fu) + lit(1.0, 1.0) * fu;
        top * (1.0 - fv) + bottom * fv
    }
}

/// The inputs of [`dim_texels_pass`]: a run of dim maps' frames (sliced alike).
struct DimPass<'a> {
    q: [f32; 3],
    ng: [f32; 3],
    inv: f32,
    off: f32,
    texel_m: f32,
    constant_bias_m: f32,
    /// The run's first cell (map index).
    first: i32,
    e1: [&'a [f32]; 3],
    e2: [&'a [f32]; 3],
    w: [&'a [f32]; 3],
}

simd::variants! {
    /// The body of [`ShadowMaps::dim_texels`], for the widest instruction set there is.
    fn dim_texels_pass(p: &DimPass<'_>, index: &mut [i32], receiver_m: &mut [f32]) = dim_texels_body;
}

/// The module doc's receiver-plane test at the nearest texel, cell by cell.
#[inline(always)]
fn dim_texels_body<A: Arith>(p: &DimPass<'_>, index: &mut [i32], receiver_m: &mut [f32]) {
    let len = index.len().min(receiver_m.len()).min(p.w[0].len());
    let (index, receiver_m) = (&mut index[..len], &mut receiver_m[..len]);
    let (e1x, e1y, e1z) = (&p.e1[0][..len], &p.e1[1][..len], &p.e1[2][..len]);
    let (e2x, e2y, e2z) = (&p.e2[0][..len], &p.e2[1][..len], &p.e2[2][..len]);
    let (wx, wy, wz) = (&p.w[0][..len], &p.w[1][..len], &p.w[2][..len]);
    let (q, ng, inv, off, texel_m) = (p.q, p.ng, p.inv, p.off, p.texel_m);
    let n = DIM_MAP_TEXELS as f32;
    // i32 throughout: f32 → i32 has a vector instruction on every x86-64, → u32 not.
    let tiles_per_row = (DIM_MAP_TEXELS / TILE) as i32;
    let map_texels = (DIM_MAP_TEXELS * DIM_MAP_TEXELS) as i32;
    let tile = TILE as i32;
    for j in 0..len {
        let u = A::mul_add(dot3::<A>(q, [e1x[j], e1y[j], e1z[j]]), inv, off);
        let v = A::mul_add(dot3::<A>(q, [e2x[j], e2y[j], e2z[j]]), inv, off);
        let z = dot3::<A>(q, [wx[j], wy[j], wz[j]]);
        let inv_mu = 1.0 / dot3::<A>(ng, [wx[j], wy[j], wz[j]]).max(MU_MIN);
        let gu = -dot3::<A>(ng, [e1x[j], e1y[j], e1z[j]]) * inv_mu * texel_m;
        let gv = -dot3::<A>(ng, [e2x[j], e2y[j], e2z[j]]) * inv_mu * texel_m;
        let bias = A::mul_add(SLOPE_BIAS * texel_m, inv_mu, p.constant_bias_m);
        // The nearest texel centre by truncation of u + 1/2 (no libm call), which
        // is rounding wherever the texel is on the map.
        let (su, sv) = (u + 0.5, v + 0.5);
        let inside = su >= 0.0 && sv >= 0.0 && su < n && sv < n;
        let (k, l) = (su.clamp(0.0, n - 1.0) as i32, sv.clamp(0.0, n - 1.0) as i32);
        let receiver = A::mul_add(gv, l as f32 - v, A::mul_add(gu, k as f32 - u, z)) + bias;
        receiver_m[j] = if inside { receiver } else { f32::INFINITY };
        // Shifts and masks: TILE and the map size are powers of two.
        let map = p.first + j as i32;
        index[j] = map * map_texels + (((l >> 2) * tiles_per_row + (k >> 2)) << 4) + ((l & (tile - 1)) << 2) + (k & (tile - 1));
    }
}

/// a·b in the instruction set's arithmetic.
#[inline(always)]
fn dot3<A: Arith>(a: [f32; 3], b: [f32; 3]) -> f32 {
    A::mul_add(a[2], b[2], A::mul_add(a[1], b[1], a[0] * b[0]))
}

/// The bounding box's centre and the largest distance of a vertex from it (with a
/// relative margin so that no vertex lands on the map's outer edge).
fn bounding_sphere(mesh: &Mesh) -> ([f64; 3], f64) {
    let Some(b) = mesh.bounding_box() else {
        return ([0.0; 3], 0.0);
    };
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
fn rasterise(mesh: &Mesh, centre_m: [f64; 3], frame: &Frame, cull_back_faces: bool, map: &mut [Tile], projected: &mut Vec<[f64; 3]>) {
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
        // (e1, e2, w) is right-handed, so a counter-clockwise triangle (outward normal)
        // facing the light has positive area here.
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        // Seen edge-on: no area of its own, its neighbours cover the texels.
        if !(area.abs() > 1e-12) || (cull_back_faces && area < 0.0) {
            continue;
        }
        let v_lo = ceil_in(a[1].min(b[1]).min(c[1]), last);
        let v_hi = floor_in(a[1].max(b[1]).max(c[1]), last);
        let u_min = a[0].min(b[0]).min(c[0]);
        let u_max = a[0].max(b[0]).max(c[0]);
        let (Some(v_lo), Some(v_hi)) = (v_lo, v_hi) else {
            continue;
        };
        // Barycentric weights and depth as affine functions g(x, y) = gx x + gy y + g0.
        let inv_area = 1.0 / area;
        let weight = |p: [f64; 3], q: [f64; 3]| {
            // Weight of the corner opposite edge p → q: the signed area of (p, q, x).
            let gx = (p[1] - q[1]) * inv_area;
            let gy = (q[0] - p[0]) * inv_area;
            let g0 = (p[0] * q[1] - p[1] * q[0]) * inv_area;
            [gx, gy, g0]
        };
        let ws = [weight(b, c), weight(c, a), weight(a, b)];
        let z = [0, 1, 2].map(|k| ws[0][k] * a[2] + ws[1][k] * b[2] + ws[2][k] * c[2]);
        let (Some(u_lo), Some(u_hi)) = (ceil_in(u_min, last), floor_in(u_max, last)) else {
            continue;
        };
        if (u_hi + 1 - u_lo.min(u_hi + 1)) * (v_hi + 1 - v_lo.min(v_hi + 1)) <= SMALL_BOX_TEXELS {
            // A few texels (a sky map's facet): test each centre, no divisions and no
            // branch on the test (inside or not is a coin toss at a facet's edges).
            for l in v_lo..=v_hi {
                let y = l as f64;
                for k in u_lo..=u_hi {
                    let x = k as f64;
                    let inside = ws.iter().fold(true, |acc, g| acc & (g[0] * x + g[1] * y + g[2] >= -EDGE_TOL));
                    let depth = if inside { (z[0] * x + z[1] * y + z[2]) as f32 } else { f32::NEG_INFINITY };
                    store(map, k, l, n, depth);
                }
            }
            continue;
        }
        let inv_gx = ws.map(|g| if g[0] != 0.0 { 1.0 / g[0] } else { 0.0 });
        for l in v_lo..=v_hi {
            let y = l as f64;
            // The x interval where every weight ≥ −tol, within the box.
            let (mut x_lo, mut x_hi) = (u_min, u_max);
            for (g, inv) in ws.iter().zip(inv_gx) {
                let c0 = g[1] * y + g[2] + EDGE_TOL;
                if g[0] > 0.0 {
                    x_lo = x_lo.max(-c0 * inv);
                } else if g[0] < 0.0 {
                    x_hi = x_hi.min(-c0 * inv);
                } else if c0 < 0.0 {
                    x_hi = f64::NEG_INFINITY;
                }
            }
            let (Some(k_lo), Some(k_hi)) = (ceil_in(x_lo, last), floor_in(x_hi, last)) else {
                continue;
            };
            for k in k_lo..=k_hi {
                store(map, k, l, n, (z[0] * k as f64 + z[1] * y + z[2]) as f32);
            }
        }
    }
}

/// Texel boxes up to this size are rasterised texel by texel.
const SMALL_BOX_TEXELS: usize = 16;

#[inline]
fn store(map: &mut [Tile], k: usize, l: usize, n: usize, depth: f32) {
    let t = texel_index(k, l, n);
    let cell = &mut map[t / (TILE * TILE)].0[t % (TILE * TILE)];
    *cell = cell.max(depth);
}

/// ⌈x⌉ clamped to [0, last], by truncation (no libm call); `None` above `last`.
fn ceil_in(x: f64, last: f64) -> Option<usize> {
    if !(x <= last) {
        return None;
    }
    let x = x.max(0.0);
    let t = x as usize;
    Some(if (t as f64) < x { t + 1 } else { t })
}

/// ⌊x⌋ clamped to [0, last]; `None` below 0.
fn floor_in(x: f64, last: f64) -> Option<usize> {
    if !(x >= 0.0) {
        return None;
    }
    Some(x.min(last) as usize)
}
