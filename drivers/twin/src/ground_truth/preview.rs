//! Preview's shading: the cell sum of mod.rs with visibility from shadow maps
//! (shadow_maps.rs) and the light loop in f32 over a structure of arrays.
//!
//! Per pixel, three passes over the lights:
//! 1. gather (scalar, culled by clusters as in shade.rs): every cell wholly above the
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
use super::shadow_maps::ShadowMaps;
use crate::geometry::vec3::dot;
use crate::geometry::{Bvh, Hit};

const SUBS: usize = SPLIT * SPLIT;
/// μ_i below this is taken as this in the BRDF (no 0/0; such lights carry n·M ≈ 0).
const MU_FLOOR: f32 = 1e-6;
/// A cell whose mean flux exceeds this many times a base cell's average gets a fine
/// shadow map (shadow_maps.rs): the sun's texels, not the sky.
const BRIGHT_FLUX_RATIO: f64 = 2.0;

#[derive(Debug, Clone, Copy)]
struct CellF32 {
    dir: [f32; 3],
    dir_integral: [f32; 3],
    radiance: [f32; 3],
    horizon_sin: f32,
}

pub(crate) struct PreviewShader<'a> {
    pub bvh: &'a Bvh,
    grid: &'a LightGrid,
    surface: Surface<'a>,
    cells: Vec<CellF32>,
    /// Per cell, the sub-cells' ∫ω dω by axis (x, y, z rows); empty without children.
    children: Vec<[[f32; SUBS]; 3]>,
    maps: ShadowMaps,
}

/// A worker's per-pixel arrays (no allocation per pixel).
#[derive(Default)]
pub(crate) struct PreviewScratch {
    fine: FineRow,
    lights: Lights,
}

/// The gathered lights of one pixel, as a structure of arrays.
#[derive(Default)]
struct Lights {
    dir: [Vec<f32>; 3],
    projected_sr: Vec<f32>,
    radiance: [Vec<f32>; 3],
    map: Vec<u32>,
    /// c_l of the module doc, per channel.
    out: [Vec<f32>; 3],
}

impl Lights {
    fn clear(&mut self) {
        for v in self.dir.iter_mut().chain(self.radiance.iter_mut()) {
            v.clear();
        }
        self.projected_sr.clear();
        self.map.clear();
    }

    #[inline]
    fn push(&mut self, dir: [f32; 3], projected_sr: f32, radiance: [f32; 3], map: usize) {
        for k in 0..3 {
            self.dir[k].push(dir[k]);
            self.radiance[k].push(radiance[k]);
        }
        self.projected_sr.push(projected_sr);
        self.map.push(map as u32);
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
        let cells: Vec<CellF32> = grid
            .cells
            .iter()
            .map(|c| CellF32 { dir: to_f32(c.dir), dir_integral: to_f32(c.dir_integral), radiance: to_f32(c.radiance), horizon_sin: c.horizon_sin as f32 })
            .collect();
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
        eprintln!("DEBUG bright {} of {}", bright.iter().filter(|&&b| b).count(), bright.len());
        let maps = ShadowMaps::build(bvh.mesh(), &dirs, &bright, threads);
        PreviewShader { bvh, grid, surface, cells, children, maps }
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
        let PreviewScratch { fine, lights } = scratch;
        self.gather(n, lights);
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
        let mut total = [0.0f32; 3];
        let [r, g, b] = &lights.out;
        for (((&map, &cr), &cg), &cb) in lights.map.iter().zip(r).zip(g).zip(b) {
            if cr == 0.0 && cg == 0.0 && cb == 0.0 {
                continue;
            }
            let v = self.maps.visibility(map as usize, q, ng);
            if v > 0.0 {
                total[0] += v * cr;
                total[1] += v * cg;
                total[2] += v * cb;
            }
        }
        total.map(f64::from)
    }

    /// Pass 1 of the module doc.
    fn gather(&self, n64: [f64; 3], lights: &mut Lights) {
        lights.clear();
        let n = to_f32(n64);
        for cluster in &self.grid.clusters {
            let c = dot(n64, cluster.axis);
            let (above, below) = if cluster.cos_radius >= 0.0 { (c > cluster.sin_radius, c < -cluster.sin_radius) } else { (false, false) };
            if below {
                continue;
            }
            for index in cluster.start..cluster.end {
                let cell = &self.cells[index];
                let cd = dot32(n, cell.dir);
                if above || cd >= cell.horizon_sin {
                    let p = dot32(n, cell.dir_integral);
                    if p > 0.0 {
                        lights.push(cell.dir, p, cell.radiance, index);
                    }
                    continue;
                }
                if cd <= -cell.horizon_sin {
                    continue;
                }
                let Some(subs) = self.children.get(index) else {
                    let p = dot32(n, cell.dir_integral);
                    if p > 0.0 {
                        lights.push(cell.dir, p, cell.radiance, index);
                    }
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
                    lights.push(m.map(|x| x / len), projected_sr, cell.radiance, index);
                }
            }
        }
    }
}

/// Pass 2 for f = ρ/π.
fn lambertian(k: [f32; 3], lights: &mut Lights) {
    let len = lights.projected_sr.len();
    for ch in 0..3 {
        let out = &mut lights.out[ch];
        out.clear();
        out.extend(lights.radiance[ch].iter().zip(&lights.projected_sr).map(|(l, p)| k[ch] * l * p));
        out.truncate(len);
    }
}

/// Pass 2 for the project's material (pixel_brdf.rs's `MaterialAtPixel::eval`, in f32,
/// with c_i = c_o = √((1 + ω_i·ω_o)/2) for the half vector's cosines):
///
/// ```text
/// f_c = k_c (1 − clamp(F0_c A + B, 0, 1)) + (F0_c + (1 − F0_c)(1 − c)⁵) · D(n·h) G2 / (4 μi μo)
/// ```
fn material(p: &MaterialF32, row: &[[f32; 2]; FINE_NODES], lights: &mut Lights) {
    let len = lights.projected_sr.len();
    for out in lights.out.iter_mut() {
        out.clear();
        out.resize(len, 0.0);
    }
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
