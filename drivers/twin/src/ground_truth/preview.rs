//! Preview's shading: the cell sum of mod.rs with visibility from shadow maps
//! (shadow_maps.rs) and the light loop in f32 over a structure of arrays.
//!
//! Per pixel, three passes over the lights:
//! 1. gather (n·ω̂ and n·M of every cell in one vectorised pass, then a scalar pass
//!    that keeps what is above the horizon): every cell wholly above the
//!    shading horizon is a light at its mean direction with projected solid angle
//!    n·M; a cell the horizon cuts is its 4 × 4 sub-cells above the horizon merged into
//!    one light at their mean direction with Σ max(0, n·M_sub) (shade.rs's `Merge`);
//!    each light keeps its cell's shadow map;
//! 2. BRDF (f32, branch-free, so the compiler vectorises it): per light
//!
//!    ```text
//!    c_l = L_l · f(ω_l, ω_o) · (n·M)_l
//!    ```
//!
//!    with the material's formula (pixel_brdf.rs), (A, B) read from a fine row;
//! 3. visibility (scalar: texel loads): `L_o = Σ_l V_l c_l`, V_l from the light's map.
//!
//! The differences from Reference are the coarser grid and merged horizon cells (as
//! before), f32 (about 1e-6 relative) and V from a map instead of a ray (a ramp about
//! one texel wide at shadow edges, and a bias; shadow_maps.rs).

use super::light_grid::{LightGrid, SPLIT};
use super::options::{PointBrdf, Surface};
use super::pixel_brdf::{FineRow, MaterialF32, PixelBrdf, RowCache, FINE_NODES};
use super::shadow_maps::{DimScratch, ShadowMaps};
use crate::geometry::vec3::dot;
use crate::geometry::{Bvh, Hit};

const SUBS: usize = SPLIT * SPLIT;
/// μ_i below this is taken as this in the BRDF (no 0/0; such lights carry n·M ≈ 0).
const MU_FLOOR: f32 = 1e-6;
/// A cell whose mean flux exceeds this many times a base cell's average gets a fine
/// shadow map (shadow_maps.rs): the sun's texels, not the sky.
const BRIGHT_FLUX_RATIO: f64 = 2.0;

/// The grid's cells in f32, one array per quantity (the per-pixel pass over them is
/// vectorised).
#[derive(Default)]
struct CellsF32 {
    dir: [Vec<f32>; 3],
    dir_integral: [Vec<f32>; 3],
    radiance: [Vec<f32>; 3],
    horizon_sin: Vec<f32>,
}

pub(crate) struct PreviewShader<'a> {
    pub bvh: &'a Bvh,
    surface: Surface<'a>,
    cells: CellsF32,
    /// Per cell, the sub-cells' ∫ω dω by axis (x, y, z rows); empty without children.
    children: Vec<[[f32; SUBS]; 3]>,
    maps: ShadowMaps,
}

/// A worker's per-pixel arrays (no allocation per pixel).
#[derive(Default)]
pub(crate) struct PreviewScratch {
    fine: FineRow,
    lights: Lights,
    dim: DimScratch,
    visibility: Vec<f32>,
    /// Per cell: n·ω̂ and n·M.
    cos: Vec<f32>,
    projected: Vec<f32>,
}

/// The lights of one pixel, as a structure of arrays indexed by cell (a cell below
/// the horizon has `projected_sr` 0; a cut cell the merged direction).
#[derive(Default)]
struct Lights {
    dir: [Vec<f32>; 3],
    projected_sr: Vec<f32>,
    radiance: [Vec<f32>; 3],
    /// c_l of the module doc, per channel.
    out: [Vec<f32>; 3],
    /// The cell count.
    len: usize,
}

impl Lights {
    /// One light per cell of `cells`, every one dark (`projected_sr` 0), at the
    /// cell's direction with its radiance.
    fn reset(&mut self, cells: &CellsF32) {
        let count = cells.horizon_sin.len();
        for k in 0..3 {
            self.dir[k].clear();
            self.dir[k].extend_from_slice(&cells.dir[k]);
            self.radiance[k].clear();
            self.radiance[k].extend_from_slice(&cells.radiance[k]);
            self.out[k].resize(count, 0.0);
        }
        self.projected_sr.clear();
        self.projected_sr.resize(count, 0.0);
        self.len = count;
    }

    #[inline]
    fn set(&mut self, i: usize, dir: [f32; 3], projected_sr: f32) {
        for (axis, d) in self.dir.iter_mut().zip(dir) {
            axis[i] = d;
        }
        self.projected_sr[i] = projected_sr;
    }
}

#[inline]
fn dot32(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn to_f32(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

impl<'a> PreviewShader<'a> {
    /// Converts the grid and rasterises one shadow map per cell on `threads` workers.
    pub fn new(bvh: &'a Bvh, grid: &'a LightGrid, surface: Surface<'a>, threads: usize) -> PreviewShader<'a> {
        let mut cells = CellsF32::default();
        for c in &grid.cells {
            for k in 0..3 {
                cells.dir[k].push(c.dir[k] as f32);
                cells.dir_integral[k].push(c.dir_integral[k] as f32);
                cells.radiance[k].push(c.radiance[k] as f32);
            }
            cells.horizon_sin.push(c.horizon_sin as f32);
        }
        let children = if grid.children.len() == grid.cells.len() * SUBS {
            (0..grid.cells.len())
                .map(|i| {
                    let subs = grid.children_of(i);
                    [0, 1, 2].map(|k| std::array::from_fn(|s| subs.get(s).map_or(0.0, |c| if c.radiance == [0.0; 3] { 0.0 } else { c.dir_integral[k] as f32 })))
                })
                .collect()
        } else {
            Vec::new()
        };
        let flux = |c: &super::light_grid::LightCell| (c.radiance[0] + c.radiance[1] + c.radiance[2]) / 3.0 * c.solid_angle_sr;
        // The average flux of a base cell, as light_grid.rs's refinement measures it.
        let mean_flux = grid.cells.iter().map(flux).sum::<f64>() / (2 * grid.rows * grid.rows).max(1) as f64;
        let bright: Vec<bool> = grid.cells.iter().map(|c| flux(c) > BRIGHT_FLUX_RATIO * mean_flux).collect();
        let dirs: Vec<[f64; 3]> = grid.cells.iter().map(|c| c.dir).collect();
        let maps = ShadowMaps::build(bvh.mesh(), &dirs, &bright, threads);
        PreviewShader { bvh, surface, cells, children, maps }
    }

    /// L_o toward `wo` (unit, from the surface to the eye). Zero for a back face.
    pub fn radiance(&self, hit: &Hit, wo: [f64; 3], rows: &mut RowCache, scratch: &mut PreviewScratch) -> [f64; 3] {
        if !hit.front_face {
            return [0.0; 3];
        }
        let n = hit.shading_normal;
        let point = self.surface.at(hit.uv);
        if matches!(point, PointBrdf::Material(_)) && !(dot(n, wo) > 0.0) {
            // The material reflects nothing toward a direction below its shading horizon.
            return [0.0; 3];
        }
        let PreviewScratch { fine, lights, dim, visibility, cos, projected } = scratch;
        self.gather(n, lights, cos, projected);
        match PixelBrdf::new(&point, n, wo, rows) {
            PixelBrdf::Lambertian(k) => lambertian(to_f32(k), lights),
            PixelBrdf::Material(m) => {
                let (params, row) = m.to_f32(fine);
                material(&params, row, lights);
            }
        }
        let origin = self.bvh.shadow_origin(hit);
        let c = self.maps.centre_m();
        let q = [0, 1, 2].map(|k| (origin[k] - c[k]) as f32);
        let ng = to_f32(hit.geometric_normal);
        self.maps.cell_visibility(q, ng, &lights.projected_sr, visibility, dim);
        let len = lights.len;
        let [r, g, b] = &lights.out;
        let (r, g, b, v) = (&r[..len], &g[..len], &b[..len], &visibility[..len]);
        // Lane-wise partial sums, so that the sum vectorises.
        const LANES: usize = 8;
        let mut acc = [[0.0f32; LANES]; 3];
        let whole = len - len % LANES;
        for base in (0..whole).step_by(LANES) {
            let [ar, ag, ab] = &mut acc;
            for (l, ((sr, sg), sb)) in ar.iter_mut().zip(ag.iter_mut()).zip(ab.iter_mut()).enumerate() {
                let i = base + l;
                *sr += v[i] * r[i];
                *sg += v[i] * g[i];
                *sb += v[i] * b[i];
            }
        }
        let mut total = acc.map(|a| a.iter().sum::<f32>());
        for i in whole..len {
            total[0] += v[i] * r[i];
            total[1] += v[i] * g[i];
            total[2] += v[i] * b[i];
        }
        total.map(f64::from)
    }

    /// Pass 1 of the module doc.
    fn gather(&self, n64: [f64; 3], lights: &mut Lights, cos: &mut Vec<f32>, projected: &mut Vec<f32>) {
        let n = to_f32(n64);
        let cells = &self.cells;
        let count = cells.horizon_sin.len();
        lights.reset(cells);
        let [dx, dy, dz] = &cells.dir;
        let [mx, my, mz] = &cells.dir_integral;
        // n·ω̂ and n·M of every cell in one branch-free pass (the compiler vectorises it).
        cos.clear();
        cos.extend(dx.iter().zip(dy).zip(dz).map(|((x, y), z)| n[0] * x + n[1] * y + n[2] * z));
        projected.clear();
        projected.extend(mx.iter().zip(my).zip(mz).map(|((x, y), z)| n[0] * x + n[1] * y + n[2] * z));
        let (cos, projected, hs) = (&cos[..count], &projected[..count], &cells.horizon_sin[..count]);
        for i in 0..count {
            let (cd, p) = (cos[i], projected[i]);
            if cd <= -hs[i] {
                continue;
            }
            let subs = if cd >= hs[i] { None } else { self.children.get(i) };
            let Some(subs) = subs else {
                // Wholly above the horizon (or cut, with no sub-cells): n·M is exact
                // (or its clamp is the best there is).
                lights.projected_sr[i] = p.max(0.0);
                continue;
            };
            // Lane-wise partial sums (independent lanes vectorise; a float reduction
            // in one accumulator would not).
            let (mut proj, mut m) = ([0.0f32; SUBS], [[0.0f32; SUBS]; 3]);
            for s in 0..SUBS {
                let p = n[0] * subs[0][s] + n[1] * subs[1][s] + n[2] * subs[2][s];
                let on = if p > 0.0 { 1.0 } else { 0.0 };
                proj[s] = p * on;
                for k in 0..3 {
                    m[k][s] = subs[k][s] * on;
                }
            }
            let projected_sr: f32 = proj.iter().sum();
            let m = m.map(|row| row.iter().sum::<f32>());
            let len = dot32(m, m).sqrt();
            if projected_sr > 0.0 && len > 0.0 {
                lights.set(i, m.map(|x| x / len), projected_sr);
            }
        }
    }
}

/// Pass 2 for f = ρ/π.
fn lambertian(k: [f32; 3], lights: &mut Lights) {
    let len = lights.len;
    for ((out, radiance), k) in lights.out.iter_mut().zip(&lights.radiance).zip(k) {
        for ((o, l), p) in out[..len].iter_mut().zip(&radiance[..len]).zip(&lights.projected_sr[..len]) {
            *o = k * l * p;
        }
    }
}

/// Pass 2 for the project's material (pixel_brdf.rs's `MaterialAtPixel::eval`, in f32,
/// with c_i = c_o = √((1 + ω_i·ω_o)/2) for the half vector's cosines):
///
/// ```text
/// f_c = k_c (1 − clamp(F0_c A + B, 0, 1)) + (F0_c + (1 − F0_c)(1 − c)⁵) · D(n·h) G2 / (4 μi μo)
/// ```
fn material(p: &MaterialF32, row: &[[f32; 2]; FINE_NODES], lights: &mut Lights) {
    let len = lights.len;
    let [dx, dy, dz] = &lights.dir;
    let (dx, dy, dz) = (&dx[..len], &dy[..len], &dz[..len]);
    let [lr, lg, lb] = &lights.radiance;
    let (lr, lg, lb) = (&lr[..len], &lg[..len], &lb[..len]);
    let w = &lights.projected_sr[..len];
    let [or, og, ob] = &mut lights.out;
    let (or, og, ob) = (&mut or[..len], &mut og[..len], &mut ob[..len]);
    let last = (FINE_NODES - 1) as f32;
    let a2 = p.alpha2;
    let inv_pi = std::f32::consts::FRAC_1_PI;
    for i in 0..len {
        let d = [dx[i], dy[i], dz[i]];
        let mu = dot32(p.n, d).max(MU_FLOOR);
        let dwo = dot32(p.wo, d);
        // (A, B) at s = √μ, linear on the fine row.
        let x = mu.min(1.0).sqrt() * last;
        let k = (x as usize).min(FINE_NODES - 2);
        let t = x - k as f32;
        let (n0, n1) = (row[k], row[k + 1]);
        let a = n0[0] + t * (n1[0] - n0[0]);
        let b = n0[1] + t * (n1[1] - n0[1]);
        let h2 = (2.0 + 2.0 * dwo).max(1e-12);
        let inv_h = 1.0 / h2.sqrt();
        let nh = (mu + p.mu_o) * inv_h;
        let c = (1.0 + dwo) * inv_h;
        let lambda_i = 0.5 * ((1.0 + a2 * (1.0 - mu * mu) / (mu * mu)).sqrt() - 1.0);
        let g2 = 1.0 / (1.0 + lambda_i + p.lambda_o);
        let tt = nh * nh * (a2 - 1.0) + 1.0;
        let common = a2 * inv_pi / (tt * tt) * g2 / (4.0 * mu * p.mu_o);
        let m = (1.0 - c).clamp(0.0, 1.0);
        let m5 = m * m * m * m * m;
        let f = |ch: usize| p.k_diffuse[ch] * (1.0 - (p.f0[ch] * a + b).clamp(0.0, 1.0)) + (p.f0[ch] + (1.0 - p.f0[ch]) * m5) * common;
        or[i] = f(0) * w[i] * lr[i];
        og[i] = f(1) * w[i] * lg[i];
        ob[i] = f(2) * w[i] * lb[i];
    }
}
