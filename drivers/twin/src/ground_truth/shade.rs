//! Outgoing radiance at one hit: the cell sum of mod.rs, cluster by cluster.
//!
//! Per pixel, once: the BRDF's pixel-only factors (pixel_brdf.rs) and the shadow-ray
//! context (occluders.rs). Per cluster: dropped when wholly below the shading horizon;
//! when wholly above and (for a Lambertian surface) clear of every possible occluder,
//! added as `k · n·Σ L M` in one step. Per cell: the exact projected solid angle n·M,
//! the BRDF at the cell's mean direction, and a shadow ray only if the cell's
//! direction can reach an occluder. A cell the horizon cuts is taken as its 4 × 4
//! sub-cells, each a cell of its own (those still cut contribute max(0, n·M_sub), an
//! error of about 0.35 δ² of E for sub-cells of δ rad, tested by the furnace). This is
//! Reference's shader; Preview's (preview.rs) merges a cut cell's sub-cells above the
//! horizon into one light.

use super::light_grid::{LightCell, LightGrid};
use super::occluders::{Occluders, PointOccluders};
use super::options::Surface;
use super::pixel_brdf::{PixelBrdf, RowCache};
use super::preview::PreviewScratch;
use crate::geometry::vec3::dot;
use crate::geometry::{Bvh, Hit};

pub(crate) struct Shader<'a> {
    pub bvh: &'a Bvh,
    pub occluders: &'a Occluders,
    pub grid: &'a LightGrid,
    pub surface: Surface<'a>,
}

/// What a worker thread keeps between pixels (no allocation per pixel).
#[derive(Default)]
pub(crate) struct Scratch {
    rows: RowCache,
    candidates: Vec<u32>,
    preview: PreviewScratch,
}

impl Scratch {
    /// What Preview's shader (preview.rs) uses of it.
    pub(crate) fn for_preview(&mut self) -> (&mut RowCache, &mut PreviewScratch) {
        (&mut self.rows, &mut self.preview)
    }
}

struct PixelContext<'p> {
    n: [f64; 3],
    brdf: PixelBrdf<'p>,
    occ: PointOccluders<'p>,
}

impl PixelContext<'_> {
    /// Adds one light at unit `dir` with projected solid angle `projected_sr` (> 0).
    #[inline]
    fn add(&self, total: &mut [f64; 3], radiance: [f64; 3], dir: [f64; 3], projected_sr: f64, clear: bool) {
        let f = self.brdf.eval(dir, dot(self.n, dir));
        if f.iter().all(|&x| x == 0.0) {
            return;
        }
        if !clear && self.occ.occluded(dir) {
            return;
        }
        for ch in 0..3 {
            total[ch] += radiance[ch] * f[ch] * projected_sr;
        }
    }

    #[inline]
    fn add_cell(&self, total: &mut [f64; 3], cell: &LightCell, clear: bool) {
        let projected_sr = dot(self.n, cell.dir_integral);
        if projected_sr > 0.0 {
            self.add(total, cell.radiance, cell.dir, projected_sr, clear);
        }
    }
}

impl Shader<'_> {
    /// L_o toward `wo` (unit, from the surface to the eye). Zero for a back face.
    pub fn radiance(&self, hit: &Hit, wo: [f64; 3], scratch: &mut Scratch) -> [f64; 3] {
        if !hit.front_face {
            return [0.0; 3];
        }
        let n = hit.shading_normal;
        let point = self.surface.at(hit.uv);
        if matches!(point, super::options::PointBrdf::Material(_)) && !(dot(n, wo) > 0.0) {
            // The material reflects nothing toward a direction below its shading horizon.
            return [0.0; 3];
        }
        let origin = self.bvh.shadow_origin(hit);
        let Scratch { rows, candidates, .. } = scratch;
        let ctx = PixelContext { n, brdf: PixelBrdf::new(&point, n, wo, rows), occ: self.occluders.for_point(origin, n, candidates) };
        let lambertian = ctx.brdf.lambertian();
        let mut total = [0.0; 3];
        for cluster in &self.grid.clusters {
            let c = dot(n, cluster.axis);
            let (above, below) = if cluster.cos_radius >= 0.0 { (c > cluster.sin_radius, c < -cluster.sin_radius) } else { (false, false) };
            if below {
                continue;
            }
            let clear = ctx.occ.cone_is_clear(cluster.axis, cluster.cos_radius, cluster.sin_radius);
            if let (true, true, Some(k)) = (above, clear, lambertian) {
                for ch in 0..3 {
                    total[ch] += k[ch] * dot(n, cluster.radiance_dir_integral[ch]);
                }
                continue;
            }
            for index in cluster.start..cluster.end {
                let cell = &self.grid.cells[index];
                if above {
                    ctx.add_cell(&mut total, cell, clear);
                    continue;
                }
                let cd = dot(n, cell.dir);
                if cd <= -cell.horizon_sin {
                    continue;
                }
                if cd >= cell.horizon_sin {
                    ctx.add_cell(&mut total, cell, clear);
                    continue;
                }
                let subs = self.grid.children_of(index);
                if subs.is_empty() {
                    ctx.add_cell(&mut total, cell, clear);
                    continue;
                }
                // Cut by the horizon: each sub-cell on its own side of it.
                for sub in subs {
                    ctx.add_cell(&mut total, sub, clear);
                }
            }
        }
        total
    }
}
