//! Outgoing radiance at one hit: the cell sum of mod.rs with horizon splitting and one
//! shadow ray per (sub-)cell.

use super::light_grid::{LightCell, LightGrid};
use super::options::{PointBrdf, Surface};
use crate::geometry::vec3::dot;
use crate::geometry::{Bvh, Hit, Ray};

pub(crate) struct Shader<'a> {
    pub bvh: &'a Bvh,
    pub grid: &'a LightGrid,
    pub surface: Surface<'a>,
    /// Split horizon cells into the grid's children (Reference) or not (Preview).
    pub split: bool,
    /// Shadow rays ignore hits nearer than this (self-intersection at the origin):
    /// 1e-9 of the object's size, far below any feature, far above rounding.
    pub self_hit_m: f64,
}

impl Shader<'_> {
    /// L_o toward `wo` (unit, from the surface to the eye). Zero for a back face.
    pub fn radiance(&self, hit: &Hit, wo: [f64; 3]) -> [f64; 3] {
        if !hit.front_face {
            return [0.0; 3];
        }
        let brdf = self.surface.at(hit.uv);
        let origin = self.bvh.shadow_origin(hit);
        let mut total = [0.0; 3];
        for (i, cell) in self.grid.cells.iter().enumerate() {
            self.add_cell(&mut total, i, cell, hit.shading_normal, wo, origin, &brdf, self.split);
        }
        total
    }

    #[allow(clippy::too_many_arguments)]
    fn add_cell(&self, total: &mut [f64; 3], index: usize, cell: &LightCell, n: [f64; 3], wo: [f64; 3], origin: [f64; 3], brdf: &PointBrdf, split: bool) {
        let c = dot(n, cell.dir);
        if c <= -cell.horizon_sin {
            return;
        }
        let projected_sr = dot(n, cell.dir_integral);
        if c < cell.horizon_sin && split {
            for sub in self.grid.children_of(index) {
                self.add_cell(total, 0, sub, n, wo, origin, brdf, false);
            }
            return;
        }
        // Wholly above the horizon: n·∫ω dω is exact. Cut at the last level: clamped.
        if !(projected_sr > 0.0) {
            return;
        }
        let f = brdf.eval(n, cell.dir, wo);
        if f.iter().all(|&x| x == 0.0) {
            return;
        }
        let Ok(ray) = Ray::new(origin, cell.dir) else { return };
        if self.bvh.occluded_between(&ray, self.self_hit_m, f64::INFINITY) {
            return;
        }
        for ch in 0..3 {
            total[ch] += cell.radiance[ch] * f[ch] * projected_sr;
        }
    }
}
