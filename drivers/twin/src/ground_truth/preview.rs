//! Preview's shading: the cell sum of mod.rs with visibility from shadow maps
//! (shadow_maps.rs) and the light loop in f32 over a structure of arrays.
//!
//! Per pixel:
//! 0. clusters (light_grid.rs) wholly below the shading horizon are dropped; the rest
//!    make runs of contiguous cells, each marked wholly above the horizon or not;
//! 1. per run, branch-free passes the compiler vectorises (simd.rs): each cell's n·ω̂
//!    and n·M, whether it is below the horizon, plain (wholly above, or cut with no
//!    sub-cells: a light at its mean direction with projected solid angle max(0, n·M))
//!    or special (cut with sub-cells, or with a fine shadow map), its dim-map texel and
//!    receiver depth, and where its μ = n·ω̂ lies on the material's (A, B) row;
//! 2. over the runs' cells, a scalar pass (texel loads, no branch): V of each plain
//!    cell from its dim map's nearest texel; the lit plain cells with n·M > 0 are packed
//!    into the light arrays with weight V·n·M, and the special cells are noted;
//! 3. the special cells: a cut cell is its 4 × 4 sub-cells above the horizon merged
//!    into one light at their mean direction with Σ max(0, n·M_sub) (shade.rs's
//!    `Merge`); V from its dim map or its fine map (filtered; a fine map shared by
//!    several bright cells is looked up once per pixel); appended to the packed lights;
//! 4. (A, B) of each packed light's μ from the fine row (scalar loads), then the BRDF
//!    (f32, branch-free, vectorised) and the sum
//!
//!    ```text
//!    L_o = Σ_l L_l · f(ω_l, ω_o) · V_l (n·M)_l
//!    ```
//!
//!    with the material's formula (pixel_brdf.rs).
//!
//! The whole pixel runs inside one AVX2 + FMA function where the CPU has them (simd.rs).
//! Cells below the horizon in a run cost the vectorised passes and one step of pass 2,
//! and cells of clusters wholly below it nothing.
//!
//! The differences from Reference are the coarser grid and merged horizon cells (as
//! before), f32 (about 1e-6 relative; FMA or not by CPU, simd.rs) and V from a map
//! instead of a ray (a ramp about one texel wide at shadow edges, and a bias;
//! shadow_maps.rs).

use super::light_grid::{LightGrid, SPLIT};
use super::options::{PointBrdf, Surface};
use super::pixel_brdf::{FineRow, MaterialF32, PixelBrdf, RowCache, FINE_NODES};
use super::shadow_maps::ShadowMaps;
use super::simd::{self, Arith};
use crate::geometry::vec3::{dot, normalized};
use crate::geometry::{Bvh, Hit};

const SUBS: usize = SPLIT * SPLIT;
/// μ_i below this is taken as this in the BRDF (no 0/0; such lights carry n·M ≈ 0).
const MU_FLOOR: f32 = 1e-6;
/// A cell whose mean flux exceeds this many times a base cell's average gets a fine
/// shadow map (shadow_maps.rs): the sun's texels, not the sky.
const BRIGHT_FLUX_RATIO: f64 = 2.0;
/// Bright cells this close (rad) to a group's first share its fine shadow map: a sun
/// of 1° radius refined to a 512-row probe's 0.7° texels is a few maps, not dozens (a
/// map costs 512² texels to draw and a filtered lookup per pixel).
const FINE_MAP_SHARE_RAD: f64 = 0.7 * std::f64::consts::PI / 180.0;

/// The grid's cells in f32, one array per quantity (the per-pixel passes over them
/// are vectorised).
#[derive(Default)]
struct CellsF32 {
    dir: [Vec<f32>; 3],
    dir_integral: [Vec<f32>; 3],
    radiance: [Vec<f32>; 3],
    horizon_sin: Vec<f32>,
    /// 1 where the cell has a fine shadow map (shadow_maps.rs), else 0.
    bright: Vec<i32>,
}

/// A cluster's cells and the cone that holds them (light_grid.rs's `LightCluster`).
struct Cone {
    start: usize,
    end: usize,
    axis: [f64; 3],
    cos_radius: f64,
    sin_radius: f64,
}

pub(crate) struct PreviewShader<'a> {
    pub bvh: &'a Bvh,
    surface: Surface<'a>,
    cells: CellsF32,
    clusters: Vec<Cone>,
    /// Per cell, the sub-cells' ∫ω dω by axis (x, y, z rows); empty without children.
    children: Vec<[[f32; SUBS]; 3]>,
    maps: Maps<'a>,
    fine_maps: usize,
}

/// A shader's shadow maps: its own, or a scene's prepared ones (`PreviewLights`).
enum Maps<'a> {
    Own(ShadowMaps),
    Shared(&'a ShadowMaps),
}

impl std::ops::Deref for Maps<'_> {
    type Target = ShadowMaps;
    fn deref(&self) -> &ShadowMaps {
        match self {
            Maps::Own(m) => m,
            Maps::Shared(m) => m,
        }
    }
}

/// What Preview's lights cost to set up, kept for several views of one scene (object,
/// probe, rotation and mask): its light grid and one shadow map per cell. Neither
/// depends on the camera, as the object's BVH does not, so a viewer previewing views
/// builds them once.
pub struct PreviewLights {
    pub(crate) grid: LightGrid,
    maps: ShadowMaps,
    fine_maps: usize,
}

impl PreviewLights {
    /// The lights of `grid` (Preview's, `light_grid_for`) for the object in `bvh`.
    pub(crate) fn build(bvh: &Bvh, grid: LightGrid, threads: usize) -> PreviewLights {
        let (maps, fine_maps) = build_maps(bvh, &grid, threads);
        PreviewLights { grid, maps, fine_maps }
    }
}

/// One shadow map per cell of `grid` (bright cells' finer, shared by near ones), and
/// how many fine maps there are.
fn build_maps(bvh: &Bvh, grid: &LightGrid, threads: usize) -> (ShadowMaps, usize) {
    let flux = |c: &super::light_grid::LightCell| (c.radiance[0] + c.radiance[1] + c.radiance[2]) / 3.0 * c.solid_angle_sr;
    // The average flux of a base cell, as light_grid.rs's refinement measures it.
    let mean_flux = grid.cells.iter().map(flux).sum::<f64>() / (2 * grid.rows * grid.rows).max(1) as f64;
    let bright: Vec<bool> = grid.cells.iter().map(|c| flux(c) > BRIGHT_FLUX_RATIO * mean_flux).collect();
    let dirs: Vec<[f64; 3]> = grid.cells.iter().map(|c| c.dir).collect();
    let (fine_dirs, fine_of_cell) = fine_map_groups(grid, &bright);
    (ShadowMaps::build(bvh.mesh(), &dirs, &fine_dirs, &fine_of_cell, threads), fine_dirs.len())
}

/// Cells `start..end`, contiguous, of clusters not wholly below the horizon; `above`:
/// every one of them wholly above it.
#[derive(Debug, Clone, Copy)]
struct Run {
    start: usize,
    end: usize,
    above: bool,
}

/// A worker's per-pixel arrays (no allocation per pixel).
#[derive(Default)]
pub(crate) struct PreviewScratch {
    fine: FineRow,
    runs: Vec<Run>,
    lights: Lights,
    /// The pixel's special cells: (cell, slot).
    specials: Vec<[u32; 2]>,
    /// V of each fine map at this pixel, NaN until needed.
    fine_v: Vec<f32>,
}

/// The lights of one pixel by slot, as a structure of arrays: the runs' cells one after
/// another, then the special cells' lights. Long contiguous arrays, so that the
/// vectorised passes have few remainders.
#[derive(Default)]
struct Lights {
    dir: [Vec<f32>; 3],
    radiance: [Vec<f32>; 3],
    /// max(0, n·M) of a plain cell, else 0; 1 where special, else 0 (module doc).
    plain_sr: Vec<f32>,
    special: Vec<i32>,
    /// The dim map's texel and receiver depth (shadow_maps.rs).
    texel: Vec<i32>,
    receiver_m: Vec<f32>,
    /// V (n·M): visibility times projected solid angle; 0 = no light.
    weight: Vec<f32>,
    /// The position of μ on the (A, B) row, then A; and B.
    parts: [Vec<f32>; 2],
    /// L f V (n·M) per channel (the material's pass 4).
    out: [Vec<f32>; 3],
}

impl Lights {
    /// Room for `slots` lights.
    fn reserve(&mut self, slots: usize) {
        for v in self.dir.iter_mut().chain(&mut self.radiance).chain(&mut self.parts).chain(&mut self.out) {
            v.resize(slots, 0.0);
        }
        for v in [&mut self.plain_sr, &mut self.receiver_m, &mut self.weight] {
            v.resize(slots, 0.0);
        }
        self.special.resize(slots, 0);
        self.texel.resize(slots, 0);
    }
}

#[inline]
fn dot32(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn to_f32(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

/// The BRDF of one pixel in the form the passes take.
enum Brdf<'r> {
    /// ρ/π.
    Lambertian([f32; 3]),
    Material(MaterialF32, &'r [[f32; 2]; FINE_NODES]),
}

impl<'a> PreviewShader<'a> {
    /// Converts the grid and rasterises one shadow map per cell on `threads` workers.
    pub fn new(bvh: &'a Bvh, grid: &'a LightGrid, surface: Surface<'a>, threads: usize) -> PreviewShader<'a> {
        let (maps, fine_maps) = build_maps(bvh, grid, threads);
        Self::with_maps(bvh, grid, surface, Maps::Own(maps), fine_maps)
    }

    /// The shader over a scene's prepared lights (their grid and shadow maps).
    pub fn with_lights(bvh: &'a Bvh, lights: &'a PreviewLights, surface: Surface<'a>) -> PreviewShader<'a> {
        Self::with_maps(bvh, &lights.grid, surface, Maps::Shared(&lights.maps), lights.fine_maps)
    }

    fn with_maps(bvh: &'a Bvh, grid: &'a LightGrid, surface: Surface<'a>, maps: Maps<'a>, fine_maps: usize) -> PreviewShader<'a> {
        let mut cells = CellsF32::default();
        for c in &grid.cells {
            for k in 0..3 {
                cells.dir[k].push(c.dir[k] as f32);
                cells.dir_integral[k].push(c.dir_integral[k] as f32);
                cells.radiance[k].push(c.radiance[k] as f32);
            }
            cells.horizon_sin.push(c.horizon_sin as f32);
        }
        let clusters = grid
            .clusters
            .iter()
            .map(|c| Cone { start: c.start, end: c.end.min(grid.cells.len()), axis: c.axis, cos_radius: c.cos_radius, sin_radius: c.sin_radius })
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
        cells.bright = (0..grid.cells.len()).map(|i| i32::from(maps.bright_map(i).is_some())).collect();
        PreviewShader { bvh, surface, cells, clusters, children, maps, fine_maps }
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
        let origin = self.bvh.shadow_origin(hit);
        let c = self.maps.centre_m();
        let q = [0, 1, 2].map(|k| (origin[k] - c[k]) as f32);
        let ng = to_f32(hit.geometric_normal);
        shade_pixel(self, &point, n, wo, q, ng, rows, scratch)
    }

    /// Pass 0: the runs of cells in clusters not wholly below the horizon of `n`
    /// (neighbouring clusters of the same kind joined).
    fn runs(&self, n: [f64; 3], runs: &mut Vec<Run>) {
        runs.clear();
        for cl in &self.clusters {
            let c = dot(n, cl.axis);
            let (above, below) = if cl.cos_radius >= 0.0 { (c > cl.sin_radius, c < -cl.sin_radius) } else { (false, false) };
            if below || cl.start >= cl.end {
                continue;
            }
            match runs.last_mut() {
                Some(last) if last.end == cl.start && last.above == above => last.end = cl.end,
                _ => runs.push(Run { start: cl.start, end: cl.end, above }),
            }
        }
    }
}

simd::variants! {
    /// The passes of the module doc for one pixel (the body of [`PreviewShader::radiance`]).
    #[allow(clippy::too_many_arguments)]
    fn shade_pixel(
        shader: &PreviewShader<'_>,
        point: &PointBrdf,
        n: [f64; 3],
        wo: [f64; 3],
        q: [f32; 3],
        ng: [f32; 3],
        rows: &mut RowCache,
        scratch: &mut PreviewScratch,
    ) -> [f64; 3] = shade_pixel_body;
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn shade_pixel_body<A: Arith>(
    shader: &PreviewShader<'_>,
    point: &PointBrdf,
    n: [f64; 3],
    wo: [f64; 3],
    q: [f32; 3],
    ng: [f32; 3],
    rows: &mut RowCache,
    scratch: &mut PreviewScratch,
) -> [f64; 3] {
    let PreviewScratch { fine, runs, lights, specials, fine_v } = scratch;
    let brdf = match PixelBrdf::new(point, n, wo, rows) {
        PixelBrdf::Lambertian(k) => Brdf::Lambertian(to_f32(k)),
        PixelBrdf::Material(m) => {
            let (params, row) = m.to_f32(fine);
            Brdf::Material(params, row)
        }
    };
    shader.runs(n, runs);
    let n = to_f32(n);
    let cells = &shader.cells;
    let count = cells.horizon_sin.len();
    // The runs hold each cell at most once, and the special lights are as many as
    // the special cells at most.
    lights.reserve(2 * count);
    // One slot more than there are cells: the branch-free note below always writes.
    specials.resize(count + 1, [0; 2]);
    let Lights { dir, radiance, plain_sr, special, texel, receiver_m, weight, parts, out } = lights;
    // Pass 1.
    let mut len = 0;
    for run in runs.iter() {
        let (r, s) = (run.start..run.end, len..len + (run.end - run.start));
        let input = Classify {
            n,
            dir: [0, 1, 2].map(|k| &cells.dir[k][r.clone()]),
            m: [0, 1, 2].map(|k| &cells.dir_integral[k][r.clone()]),
            horizon_sin: &cells.horizon_sin[r.clone()],
            bright: &cells.bright[r.clone()],
            above: run.above,
            has_children: !shader.children.is_empty(),
        };
        classify(&input, &mut plain_sr[s.clone()], &mut special[s.clone()], &mut parts[0][s.clone()]);
        shader.maps.dim_texels(q, ng, r, &mut texel[s.clone()], &mut receiver_m[s.clone()]);
        len = s.end;
    }
    // Pass 2: a texel load each, and no branch (lit and shadowed mix
    // unpredictably): every cell is written at `len` and kept (`len` advanced) if
    // lit with n·M > 0; the special cells are noted, also without a branch. The
    // packed position never passes the slot, so the slot arrays pack in place.
    let (hs, [dx, dy, dz], [mx, my, mz], [lr, lg, lb]) = (&cells.horizon_sin, &cells.dir, &cells.dir_integral, &cells.radiance);
    let [pa, pb] = parts;
    let mut n_special = 0;
    let (mut slot, slots) = (0, len);
    len = 0;
    for run in runs.iter() {
        for i in run.start..run.end.min(count) {
            if slot >= slots {
                break;
            }
            let lit = shader.maps.dim_lit(texel[slot], receiver_m[slot]);
            let w = if lit { plain_sr[slot] } else { 0.0 };
            (dir[0][len], dir[1][len], dir[2][len]) = (dx[i], dy[i], dz[i]);
            (radiance[0][len], radiance[1][len], radiance[2][len]) = (lr[i], lg[i], lb[i]);
            (weight[len], pa[len]) = (w, pa[slot]);
            len += usize::from(w > 0.0);
            specials[n_special] = [i as u32, slot as u32];
            n_special = (n_special + special[slot] as usize).min(count);
            slot += 1;
        }
    }
    // Pass 3.
    let plain_end = len;
    fine_v.clear();
    fine_v.resize(shader.fine_maps, f32::NAN);
    for &[i, slot] in &specials[..n_special] {
        let (i, slot) = (i as usize, slot as usize);
        let mut d = [dx[i], dy[i], dz[i]];
        let cd = dot32(n, d);
        let mut projected_sr = dot32(n, [mx[i], my[i], mz[i]]).max(0.0);
        if cd <= -hs[i] {
            continue;
        }
        if cd < hs[i] {
            if let Some(subs) = shader.children.get(i) {
                // Cut by the horizon: the sub-cells above it, merged.
                let (sum, m) = merge_sub_cells(n, subs);
                let m_len = dot32(m, m).sqrt();
                if !(sum > 0.0 && m_len > 0.0) {
                    continue;
                }
                (d, projected_sr) = (m.map(|x| x / m_len), sum);
            }
        }
        let v = match shader.maps.bright_map(i) {
            Some(map) => match fine_v.get_mut(map) {
                // A fine map's V is the same for every cell that shares it.
                Some(v) if v.is_nan() => {
                    *v = shader.maps.fine_visibility(map, q, ng);
                    *v
                }
                Some(v) => *v,
                None => shader.maps.fine_visibility(map, q, ng),
            },
            None => f32::from(u8::from(shader.maps.dim_lit(texel[slot], receiver_m[slot]))),
        };
        let w = v * projected_sr;
        if !(w > 0.0) || len >= weight.len() {
            continue;
        }
        for k in 0..3 {
            dir[k][len] = d[k];
        }
        for (k, l) in [lr[i], lg[i], lb[i]].into_iter().enumerate() {
            radiance[k][len] = l;
        }
        weight[len] = w;
        len += 1;
    }
    // Pass 4.
    if let Brdf::Material(_, row) = &brdf {
        let tail = plain_end..len;
        row_positions([0, 1, 2].map(|k| &dir[k][tail.clone()]), n, &mut pa[tail]);
        parts_from_row(row, &mut pa[..len], &mut pb[..len]);
    }
    let all = LightSlices {
        dir: [0, 1, 2].map(|k| &dir[k][..len]),
        radiance: [0, 1, 2].map(|k| &radiance[k][..len]),
        weight: &weight[..len],
        parts: [&pa[..len], &pb[..len]],
    };
    brdf_sum(&brdf, &all, out).map(f64::from)
}

/// Σ max(0, n·M_sub) over a cut cell's sub-cells, and Σ M_sub over those with
/// n·M_sub > 0. Lane-wise, then summed as a tree (independent lanes vectorise, and a tree is
/// four additions deep where a float reduction in one accumulator is sixteen).
#[inline]
fn merge_sub_cells(n: [f32; 3], subs: &[[f32; SUBS]; 3]) -> (f32, [f32; 3]) {
    let (mut proj, mut m) = ([0.0f32; SUBS], [[0.0f32; SUBS]; 3]);
    for s in 0..SUBS {
        let p = n[0] * subs[0][s] + n[1] * subs[1][s] + n[2] * subs[2][s];
        let on = if p > 0.0 { 1.0 } else { 0.0 };
        proj[s] = p * on;
        for k in 0..3 {
            m[k][s] = subs[k][s] * on;
        }
    }
    (tree_sum(proj), m.map(tree_sum))
}

#[inline]
fn tree_sum(a: [f32; SUBS]) -> f32 {
    let b: [f32; 8] = std::array::from_fn(|i| a[i] + a[i + 8]);
    let c: [f32; 4] = std::array::from_fn(|i| b[i] + b[i + 4]);
    (c[0] + c[2]) + (c[1] + c[3])
}

/// The bright cells in groups whose directions lie within `FINE_MAP_SHARE_RAD` of the
/// group's first (greedy, in cell order): one fine shadow map per group, at the group's
/// flux-weighted mean direction. Returns the groups' directions and each cell's group.
fn fine_map_groups(grid: &LightGrid, bright: &[bool]) -> (Vec<[f64; 3]>, Vec<Option<usize>>) {
    let cos_share = FINE_MAP_SHARE_RAD.cos();
    let mut firsts: Vec<[f64; 3]> = Vec::new();
    let mut sums: Vec<[f64; 3]> = Vec::new();
    let mut of_cell = vec![None; grid.cells.len()];
    for (j, c) in grid.cells.iter().enumerate() {
        if !bright.get(j).copied().unwrap_or(false) {
            continue;
        }
        let g = match firsts.iter().position(|&f| dot(f, c.dir) >= cos_share) {
            Some(g) => g,
            None => {
                firsts.push(c.dir);
                sums.push([0.0; 3]);
                firsts.len() - 1
            }
        };
        let w = (c.radiance[0] + c.radiance[1] + c.radiance[2]) * c.solid_angle_sr;
        for (s, d) in sums[g].iter_mut().zip(c.dir) {
            *s += w * d;
        }
        of_cell[j] = Some(g);
    }
    let dirs = sums.iter().zip(&firsts).map(|(&s, &f)| normalized(s).unwrap_or(f)).collect();
    (dirs, of_cell)
}

/// The inputs of [`classify`]: a run of cells (sliced alike).
struct Classify<'a> {
    n: [f32; 3],
    dir: [&'a [f32]; 3],
    m: [&'a [f32]; 3],
    horizon_sin: &'a [f32],
    bright: &'a [i32],
    /// The run is wholly above the horizon.
    above: bool,
    has_children: bool,
}

simd::variants! {
    /// Pass 1 but the texels: each cell of a run as plain (`plain_sr` = max(0, n·M)),
    /// special (`special` = 1) or below the horizon (both 0), the horizon test of
    /// shade.rs made branch-free; and the row position of its μ (`row_x`).
    fn classify(input: &Classify<'_>, plain_sr: &mut [f32], special: &mut [i32], row_x: &mut [f32]) = classify_body;
}

#[inline(always)]
fn classify_body<A: Arith>(input: &Classify<'_>, plain_sr: &mut [f32], special: &mut [i32], row_x: &mut [f32]) {
    let Classify { n, dir, m, horizon_sin, bright, above: run_above, has_children } = *input;
    let len = plain_sr.len().min(special.len()).min(row_x.len()).min(horizon_sin.len()).min(bright.len()).min(dir[0].len()).min(m[0].len());
    let (dx, dy, dz) = (&dir[0][..len], &dir[1][..len], &dir[2][..len]);
    let (mx, my, mz) = (&m[0][..len], &m[1][..len], &m[2][..len]);
    let (hs, bright) = (&horizon_sin[..len], &bright[..len]);
    let (plain_sr, special, row_x) = (&mut plain_sr[..len], &mut special[..len], &mut row_x[..len]);
    let last = (FINE_NODES - 1) as f32;
    for i in 0..len {
        let cd = A::mul_add(n[2], dz[i], A::mul_add(n[1], dy[i], n[0] * dx[i]));
        let p = A::mul_add(n[2], mz[i], A::mul_add(n[1], my[i], n[0] * mx[i]));
        let above = run_above || cd >= hs[i];
        let below = !run_above && cd <= -hs[i];
        let is_special = !below && (bright[i] != 0 || (!above && has_children));
        plain_sr[i] = if below || is_special { 0.0 } else { p.max(0.0) };
        special[i] = i32::from(is_special);
        row_x[i] = cd.clamp(MU_FLOOR, 1.0).sqrt() * last;
    }
}

simd::variants! {
    /// x = √μ (FINE_NODES − 1): where each light's μ = n·ω lies on the fine row.
    fn row_positions(dir: [&[f32]; 3], n: [f32; 3], x: &mut [f32]) = row_positions_body;
}

#[inline(always)]
fn row_positions_body<A: Arith>(dir: [&[f32]; 3], n: [f32; 3], x: &mut [f32]) {
    let len = x.len().min(dir[0].len()).min(dir[1].len()).min(dir[2].len());
    let (dx, dy, dz, x) = (&dir[0][..len], &dir[1][..len], &dir[2][..len], &mut x[..len]);
    let last = (FINE_NODES - 1) as f32;
    for i in 0..len {
        let mu = A::mul_add(n[2], dz[i], A::mul_add(n[1], dy[i], n[0] * dx[i]));
        x[i] = mu.clamp(MU_FLOOR, 1.0).sqrt() * last;
    }
}

/// (A, B) linear on the fine row at positions `a` (replaced by A; B into `b`). Scalar:
/// the loads are a gather, and not every AVX2 CPU has a fast one.
fn parts_from_row(row: &[[f32; 2]; FINE_NODES], a: &mut [f32], b: &mut [f32]) {
    for (xa, xb) in a.iter_mut().zip(b.iter_mut()) {
        let x = *xa;
        let k = (x as usize).min(FINE_NODES - 2);
        let t = x - k as f32;
        let (n0, n1) = (row[k], row[k + 1]);
        *xa = n0[0] + t * (n1[0] - n0[0]);
        *xb = n0[1] + t * (n1[1] - n0[1]);
    }
}

/// Lights as slices (sliced alike): a run's cells or the packed special lights.
struct LightSlices<'a> {
    dir: [&'a [f32]; 3],
    radiance: [&'a [f32]; 3],
    /// V (n·M); 0 = no light.
    weight: &'a [f32],
    /// The material's (A, B) of each light's μ (unused for ρ/π).
    parts: [&'a [f32]; 2],
}

/// Pass 4: Σ_l L_l f(ω_l) w_l.
fn brdf_sum(brdf: &Brdf<'_>, lights: &LightSlices<'_>, out: &mut [Vec<f32>; 3]) -> [f32; 3] {
    match brdf {
        Brdf::Lambertian(k) => {
            let [r, g, b] = lambertian_sum(lights, out);
            [k[0] * r, k[1] * g, k[2] * b]
        }
        Brdf::Material(p, _) => material_sum(p, lights, out),
    }
}

simd::variants! {
    /// Σ L_l w_l per channel (f = ρ/π is outside).
    fn lambertian_sum(lights: &LightSlices<'_>, out: &mut [Vec<f32>; 3]) -> [f32; 3] = lambertian_body;
}

/// Lanes of the partial sums (independent lanes vectorise; a float reduction in one
/// accumulator would not).
const LANES: usize = 16;

#[inline(always)]
fn lambertian_body<A: Arith>(lights: &LightSlices<'_>, out: &mut [Vec<f32>; 3]) -> [f32; 3] {
    let LightSlices { radiance, weight, .. } = lights;
    let mut total = [0.0; 3];
    for ((t, l), o) in total.iter_mut().zip(radiance).zip(out.iter_mut()) {
        let len = weight.len().min(l.len()).min(o.len());
        let o = &mut o[..len];
        for ((o, l), w) in o.iter_mut().zip(&l[..len]).zip(&weight[..len]) {
            *o = l * w;
        }
        *t = lane_sum::<A>(o);
    }
    total
}

simd::variants! {
    /// Σ L_l f(ω_l, ω_o) w_l per channel for the project's material.
    fn material_sum(p: &MaterialF32, lights: &LightSlices<'_>, out: &mut [Vec<f32>; 3]) -> [f32; 3] = material_body;
}

/// Pass 4 for the project's material (pixel_brdf.rs's `MaterialAtPixel::eval`, in f32,
/// with c_i = c_o = √((1 + ω_i·ω_o)/2) for the half vector's cosines):
///
/// ```text
/// f_c = k_c (1 − clamp(F0_c A + B, 0, 1)) + (F0_c + (1 − F0_c)(1 − c)⁵) · D(n·h) G2 / (4 μi μo)
/// ```
#[inline(always)]
fn material_body<A: Arith>(p: &MaterialF32, lights: &LightSlices<'_>, out: &mut [Vec<f32>; 3]) -> [f32; 3] {
    let LightSlices { dir, radiance, weight, parts } = lights;
    let len = weight.len().min(dir[0].len()).min(dir[1].len()).min(dir[2].len());
    let len = len.min(radiance[0].len()).min(radiance[1].len()).min(radiance[2].len()).min(parts[0].len()).min(parts[1].len());
    let len = len.min(out[0].len()).min(out[1].len()).min(out[2].len());
    let (dx, dy, dz) = (&dir[0][..len], &dir[1][..len], &dir[2][..len]);
    let (lr, lg, lb) = (&radiance[0][..len], &radiance[1][..len], &radiance[2][..len]);
    let (w, pa, pb) = (&weight[..len], &parts[0][..len], &parts[1][..len]);
    let [or, og, ob] = out;
    let (or, og, ob) = (&mut or[..len], &mut og[..len], &mut ob[..len]);
    // Per light into arrays (the loop vectoriser takes this form), then summed.
    for i in 0..len {
        let t = material_term::<A>(p, [dx[i], dy[i], dz[i]], [lr[i], lg[i], lb[i]], w[i], pa[i], pb[i]);
        (or[i], og[i], ob[i]) = (t[0], t[1], t[2]);
    }
    [or, og, ob].map(|x| lane_sum::<A>(x))
}

/// Σ x by lane-wise partial sums (independent lanes vectorise; a float reduction in
/// one accumulator would not).
#[inline(always)]
fn lane_sum<A: Arith>(x: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let whole = x.len() - x.len() % LANES;
    for chunk in x[..whole].chunks_exact(LANES) {
        for (a, v) in acc.iter_mut().zip(chunk) {
            *a += v;
        }
    }
    acc.iter().sum::<f32>() + x[whole..].iter().sum::<f32>()
}

/// One light's L f w (the formula of [`material_body`]).
#[inline(always)]
fn material_term<A: Arith>(p: &MaterialF32, d: [f32; 3], l: [f32; 3], w: f32, a: f32, b: f32) -> [f32; 3] {
    let a2 = p.alpha2;
    let mu = dot3::<A>(p.n, d).max(MU_FLOOR);
    let dwo = dot3::<A>(p.wo, d);
    let h2 = A::mul_add(2.0, dwo, 2.0).max(1e-12);
    let inv_h = 1.0 / h2.sqrt();
    let nh = (mu + p.mu_o) * inv_h;
    let c = (1.0 + dwo) * inv_h;
    let lambda_i = 0.5 * ((1.0 + a2 * (1.0 - mu * mu) / (mu * mu)).sqrt() - 1.0);
    let g2 = 1.0 / (1.0 + lambda_i + p.lambda_o);
    let tt = A::mul_add(nh * nh, a2 - 1.0, 1.0);
    let common = a2 * std::f32::consts::FRAC_1_PI / (tt * tt) * g2 / (4.0 * mu * p.mu_o);
    let m = (1.0 - c).clamp(0.0, 1.0);
    let m5 = m * m * m * m * m;
    let mut out = [0.0; 3];
    for ch in 0..3 {
        let diffuse = p.k_diffuse[ch] * (1.0 - A::mul_add(p.f0[ch], a, b).clamp(0.0, 1.0));
        let f = A::mul_add(A::mul_add(1.0 - p.f0[ch], m5, p.f0[ch]), common, diffuse);
        out[ch] = f * w * l[ch];
    }
    out
}

/// a·b in the instruction set's arithmetic.
#[inline(always)]
fn dot3<A: Arith>(a: [f32; 3], b: [f32; 3]) -> f32 {
    A::mul_add(a[2], b[2], A::mul_add(a[1], b[1], a[0] * b[0]))
}
