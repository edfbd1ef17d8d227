//! A corner screen's walls lighting each other: paths of depth 2 and more
//! (projector → wall → other wall → … → surface). A frame's screen radiance `L₁` (what
//! the projector's light leaves the screen as) is followed by the light each wall
//! reflects of the other's, order by order,
//!
//! ```text
//! L_{k+1}(p) = ρ_c(p)/π · E_k(p),   E_k(p) = ∫_{other wall} L_k(s) cos θ_p cos θ_s / |s − p|² dA_s
//! L = L₁ + L₂ + … + L_depth
//! ```
//!
//! (both walls Lambertian, the light between them unoccluded: the object and the board
//! are small beside the walls and are not counted as blocking it).
//!
//! `E` is smooth away from the fold, so it is computed on blocks of `B × B` projector
//! pixels (about 64 across the frame), one *unit* per block and wall with the wall's
//! pixels of that block: its flux `Φ_s = Σ L(p) A_p` per frame, its area-weighted
//! centroid and normal. Between units the transfer `K[r][s]` (so that `E_r = Σ_s K[r][s]
//! Φ_s`, per unit of the source's mean radiance over its area) is tabulated once per rig:
//! the point-to-point kernel `cos cos / d²` between centroids where the source is far
//! (`d` above `NEAR_RADII` times its radius), else the sum of that kernel over the
//! source's pixels (near the fold, where the walls meet). Each pixel's `E` is the
//! bilinear blend of the units of its own wall at the four nearest block centres.
//! Within about a block of the fold `E` turns faster than the blend follows (a point on
//! the fold sees the other wall edge-on): there the blend is off by a few per cent of
//! `L₂` (`interwall_near_fold_rel_error`), elsewhere by a few 0.1 % (checks/interwall.rs).
//! Per frame this is one pass over the pixels for `Φ`, one product with `K` and one
//! pass for `L_{k+1}`, per order.

use super::render::par_chunks;
use super::screen::{reflectance_at, ScreenFootprints};
use super::vecm::{dot, inv_point, sub};
use super::world::RigWorld;

/// Blocks across the projector's width (the block side is width / this, rounded).
const BLOCKS_ACROSS: u32 = 64;
/// A source unit nearer than this many of its radii is summed pixel by pixel.
const NEAR_RADII: f64 = 4.0;
/// Source pixels nearer than this many pixel sizes are split into `SPLIT × SPLIT`.
const SPLIT_PIXELS: f64 = 3.0;
const SPLIT: usize = 4;

/// One block's pixels on one wall.
#[derive(Debug, Clone)]
struct Unit {
    panel: usize,
    area_m2: f64,
    centroid_m: [f64; 3],
    normal: [f64; 3],
    /// Largest distance of a pixel centre from the centroid, plus that pixel's size.
    radius_m: f64,
    pixels: Vec<u32>,
}

/// The per-rig tables of the module doc.
#[derive(Debug)]
pub(crate) struct InterwallTables {
    bounces: u32,
    units: Vec<Unit>,
    /// Row r: over `sources[r]`, K[r][s] per unit of flux (1/m²).
    sources: Vec<Vec<u32>>,
    kernel: Vec<Vec<f32>>,
    /// Per pixel: ρ_c(p)/π (0 off the screen) and its four (unit, weight) pairs.
    rho_over_pi: Vec<[f32; 3]>,
    blend: Vec<[(u32, f32); 4]>,
    area_m2: Vec<f32>,
}

fn kernel(p: [f64; 3], n_p: [f64; 3], s: [f64; 3], n_s: [f64; 3]) -> f64 {
    let d = sub(s, p);
    let r2 = dot(d, d);
    if !(r2 > 0.0) {
        return 0.0;
    }
    let (cp, cs) = (dot(n_p, d), -dot(n_s, d));
    if cp > 0.0 && cs > 0.0 { cp * cs / (r2 * r2) } else { 0.0 }
}

/// `A_q · cos cos / d²` of source pixel `f` at receiver `p`, the quad split into
/// `SPLIT²` parts (its corners interpolated bilinearly) where `p` is within a few pixel
/// sizes of it; the point kernel elsewhere or for a pixel clipped at its wall's edge.
fn pixel_transfer(p: [f64; 3], n_p: [f64; 3], f: &super::screen::Footprint) -> f64 {
    let size = f.full_area_m2.sqrt();
    let whole = f.area_m2 >= f.full_area_m2 * (1.0 - 1e-9);
    if !whole || super::vecm::norm(sub(f.centre_m, p)) > SPLIT_PIXELS * size {
        return f.area_m2 * kernel(p, n_p, f.centre_m, f.normal);
    }
    let c = &f.corners_m;
    let at = |u: f64, v: f64| [0, 1, 2].map(|k| (1.0 - u) * (1.0 - v) * c[0][k] + u * (1.0 - v) * c[1][k] + u * v * c[2][k] + (1.0 - u) * v * c[3][k]);
    let mut sum = 0.0;
    for j in 0..SPLIT {
        for i in 0..SPLIT {
            let (u, v) = ((i as f64 + 0.5) / SPLIT as f64, (j as f64 + 0.5) / SPLIT as f64);
            sum += kernel(p, n_p, at(u, v), f.normal);
        }
    }
    f.area_m2 * sum / (SPLIT * SPLIT) as f64
}

impl InterwallTables {
    /// `None` where the world's light paths take no wall-to-wall reflection.
    pub(crate) fn new(world: &RigWorld, fp: &ScreenFootprints) -> Option<InterwallTables> {
        let bounces = world.light_paths.wall_bounces(world.screen.panels.len());
        if bounces == 0 {
            return None;
        }
        let (w, h) = (fp.width_px, fp.height_px);
        let block_px = (w as f64 / BLOCKS_ACROSS as f64).round().max(1.0) as u32;
        let (blocks_w, blocks_h) = (w.div_ceil(block_px), h.div_ceil(block_px));
        let mut units: Vec<Unit> = Vec::new();
        let mut unit_of = vec![[u32::MAX; 2]; (blocks_w * blocks_h) as usize];
        for (i, f) in fp.pixels.iter().enumerate() {
            let Some(f) = f.as_ref().filter(|f| f.area_m2 > 0.0) else { continue };
            let (x, y) = (i as u32 % w, i as u32 / w);
            let b = ((y / block_px) * blocks_w + x / block_px) as usize;
            let k = f.panel as usize;
            if unit_of[b][k] == u32::MAX {
                unit_of[b][k] = units.len() as u32;
                units.push(Unit { panel: k, area_m2: 0.0, centroid_m: [0.0; 3], normal: f.normal, radius_m: 0.0, pixels: Vec::new() });
            }
            let u = &mut units[unit_of[b][k] as usize];
            u.area_m2 += f.area_m2;
            for c in 0..3 {
                u.centroid_m[c] += f.centre_m[c] * f.area_m2;
            }
            u.pixels.push(i as u32);
        }
        for u in &mut units {
            u.centroid_m = u.centroid_m.map(|c| c / u.area_m2);
            // Pixel centres' spread plus a pixel: a unit of one pixel is not a point.
            u.radius_m = u.pixels.iter().filter_map(|&i| fp.pixels[i as usize].as_ref()).map(|f| super::vecm::norm(sub(f.centre_m, u.centroid_m)) + f.full_area_m2.sqrt()).fold(0.0, f64::max);
        }
        // K[r][s] for every receiver over the units of the other wall.
        let rows: Vec<(Vec<u32>, Vec<f32>)> = super::render::par_rows(units.len() as u32, 0, |ri| {
                let r = &units[ri as usize];
                let mut sources = Vec::new();
                let mut values = Vec::new();
                for (si, s) in units.iter().enumerate() {
                    if s.panel == r.panel {
                        continue;
                    }
                    let d = super::vecm::norm(sub(s.centroid_m, r.centroid_m));
                    let k = if d > NEAR_RADII * s.radius_m {
                        kernel(r.centroid_m, r.normal, s.centroid_m, s.normal)
                    } else {
                        s.pixels.iter().filter_map(|&i| fp.pixels[i as usize].as_ref()).map(|f| pixel_transfer(r.centroid_m, r.normal, f)).sum::<f64>() / s.area_m2
                    };
                    if k > 0.0 {
                        sources.push(si as u32);
                        values.push(k as f32);
                    }
                }
                (sources, values)
            });
        let (sources, kernel): (Vec<Vec<u32>>, Vec<Vec<f32>>) = rows.into_iter().unzip();
        let refl = &world.screen.reflectance;
        let mut rho_over_pi = vec![[0f32; 3]; fp.pixels.len()];
        let mut blend = vec![[(u32::MAX, 0f32); 4]; fp.pixels.len()];
        let mut area_m2 = vec![0f32; fp.pixels.len()];
        for (i, f) in fp.pixels.iter().enumerate() {
            let Some(f) = f.as_ref().filter(|f| f.area_m2 > 0.0) else { continue };
            let k = f.panel as usize;
            let q = inv_point(&world.screen.panels[k].world_from_panel, f.centre_m);
            let rho = reflectance_at(refl, k, [q[0], q[1]]);
            rho_over_pi[i] = refl.channel_ratio_rel.map(|c| (rho * c / std::f64::consts::PI) as f32);
            area_m2[i] = f.area_m2 as f32;
            blend[i] = blend_weights(i as u32 % w, i as u32 / w, k, block_px, blocks_w, blocks_h, &unit_of);
        }
        Some(InterwallTables { bounces, units, sources, kernel, rho_over_pi, blend, area_m2 })
    }

    /// Adds the orders 2 … depth to a frame's screen radiance `L₁` (in place).
    pub(crate) fn add_bounces(&self, radiance: &mut [[f64; 3]], width_px: usize) {
        let mut order: Vec<[f32; 3]> = radiance.iter().map(|l| l.map(|c| c as f32)).collect();
        for _ in 0..self.bounces {
            let flux: Vec<[f64; 3]> = self
                .units
                .iter()
                .map(|u| {
                    let mut phi = [0.0f64; 3];
                    for &p in &u.pixels {
                        let (l, a) = (order[p as usize], f64::from(self.area_m2[p as usize]));
                        for c in 0..3 {
                            phi[c] += f64::from(l[c]) * a;
                        }
                    }
                    phi
                })
                .collect();
            let irradiance: Vec<[f32; 3]> = self
                .sources
                .iter()
                .zip(&self.kernel)
                .map(|(srcs, ks)| {
                    let mut e = [0.0f64; 3];
                    for (s, k) in srcs.iter().zip(ks) {
                        let phi = &flux[*s as usize];
                        for c in 0..3 {
                            e[c] += f64::from(*k) * phi[c];
                        }
                    }
                    e.map(|v| v as f32)
                })
                .collect();
            par_chunks(&mut order, width_px, 0, |y, row| {
                for (x, out) in row.iter_mut().enumerate() {
                    let i = y * width_px + x;
                    let mut e = [0f32; 3];
                    for (u, wgt) in self.blend[i] {
                        if u != u32::MAX {
                            for c in 0..3 {
                                e[c] += wgt * irradiance[u as usize][c];
                            }
                        }
                    }
                    *out = [0, 1, 2].map(|c| self.rho_over_pi[i][c] * e[c]);
                }
            });
            for (l, o) in radiance.iter_mut().zip(&order) {
                for c in 0..3 {
                    l[c] += f64::from(o[c]);
                }
            }
        }
    }
}

/// Bilinear weights of pixel (x, y) over the block centres around it, keeping only
/// blocks with a unit on the pixel's own wall (renormalised; its own block always has
/// one).
fn blend_weights(x: u32, y: u32, panel: usize, block_px: u32, blocks_w: u32, blocks_h: u32, unit_of: &[[u32; 2]]) -> [(u32, f32); 4] {
    let b = block_px as f64;
    let fx = ((x as f64 + 0.5) / b - 0.5).clamp(0.0, (blocks_w - 1) as f64);
    let fy = ((y as f64 + 0.5) / b - 0.5).clamp(0.0, (blocks_h - 1) as f64);
    let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(blocks_w - 1), (y0 + 1).min(blocks_h - 1));
    let (tx, ty) = (fx - x0 as f64, fy - y0 as f64);
    let corners = [(x0, y0, (1.0 - tx) * (1.0 - ty)), (x1, y0, tx * (1.0 - ty)), (x0, y1, (1.0 - tx) * ty), (x1, y1, tx * ty)];
    let mut out = [(u32::MAX, 0f32); 4];
    let mut total = 0.0;
    for (k, (bx, by, wgt)) in corners.into_iter().enumerate() {
        let u = unit_of[(by * blocks_w + bx) as usize][panel];
        if u != u32::MAX && wgt > 0.0 {
            out[k] = (u, wgt as f32);
            total += wgt;
        }
    }
    if total > 0.0 {
        for o in &mut out {
            o.1 /= total as f32;
        }
    } else {
        let own = unit_of[((y / block_px) * blocks_w + x / block_px) as usize][panel];
        out = [(own, 1.0), (u32::MAX, 0.0), (u32::MAX, 0.0), (u32::MAX, 0.0)];
    }
    out
}

