//! The printed target: a grid of texels of known reflectance on a plane, the plane's
//! `z = 0` in the target's frame, and what lies beyond the print.

use super::error::{parameter, TargetError};
use crate::rig::polygon::{area_centroid, clip_to_rect};

#[derive(Debug, Clone, PartialEq)]
pub struct TargetTexture {
    pub width_texels: u32,
    pub height_texels: u32,
    /// Row-major, row 0 at the smallest y; each in [0, 1].
    pub reflectance: Vec<f64>,
    /// Side of a square texel, metres.
    pub texel_size_m: f64,
    /// The target-frame (x, y) of texel (0, 0)'s outer corner, metres.
    pub origin_m: [f64; 2],
    /// Reflectance of everything on the plane beyond the print.
    pub background_reflectance: f64,
}

impl TargetTexture {
    pub fn validate(&self) -> Result<(), TargetError> {
        let n = self.width_texels as usize * self.height_texels as usize;
        if n == 0 {
            return Err(parameter("width_texels", self.width_texels as f64, "the print needs at least one texel in each direction"));
        }
        if self.reflectance.len() != n {
            return Err(parameter(
                "reflectance",
                self.reflectance.len() as f64,
                &format!("a {} × {} print needs {n} values", self.width_texels, self.height_texels),
            ));
        }
        if let Some(bad) = self.reflectance.iter().copied().find(|r| !(r.is_finite() && (0.0..=1.0).contains(r))) {
            return Err(parameter("reflectance", bad, "each texel's reflectance must lie in [0, 1]"));
        }
        if !(self.texel_size_m.is_finite() && self.texel_size_m > 0.0) {
            return Err(parameter("texel_size_m", self.texel_size_m, "must be positive and finite"));
        }
        if !(self.origin_m[0].is_finite() && self.origin_m[1].is_finite()) {
            return Err(parameter("origin_m", f64::NAN, "must be finite"));
        }
        if !(self.background_reflectance.is_finite() && (0.0..=1.0).contains(&self.background_reflectance)) {
            return Err(parameter("background_reflectance", self.background_reflectance, "must lie in [0, 1]"));
        }
        Ok(())
    }

    /// The exact area mean of the reflectance over a convex quadrilateral given in the
    /// target frame (metres): each texel it overlaps weighted by the clipped area, the
    /// background by what lies outside the print.
    pub fn mean_over(&self, quad: &[[f64; 2]; 4]) -> f64 {
        let s = self.texel_size_m;
        // In texel units, so texel (i, j) is the square [i, i+1] × [j, j+1].
        let q: Vec<[f64; 2]> = quad.iter().map(|p| [(p[0] - self.origin_m[0]) / s, (p[1] - self.origin_m[1]) / s]).collect();
        let total = area_centroid(&q).0.abs();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &q {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let (w, h) = (self.width_texels as f64, self.height_texels as f64);
        let i0 = lo[0].floor().max(0.0);
        let i1 = hi[0].ceil().min(w);
        let j0 = lo[1].floor().max(0.0);
        let j1 = hi[1].ceil().min(h);
        if !(total > 0.0) {
            // A footprint seen edge-on: its point's texel, if any.
            let c = q[0];
            return self.texel_or_background(c[0].floor(), c[1].floor());
        }
        // Wholly inside one texel: the common case away from the print's edges.
        if i1 - i0 == 1.0 && j1 - j0 == 1.0 && lo[0] >= i0 && hi[0] <= i1 && lo[1] >= j0 && hi[1] <= j1 {
            return self.texel_or_background(i0, j0);
        }
        let (mut sum, mut covered) = (0.0, 0.0);
        let mut j = j0;
        while j < j1 {
            let mut i = i0;
            while i < i1 {
                let area = area_centroid(&clip_to_rect(&q, [i, j], [i + 1.0, j + 1.0])).0.abs();
                if area > 0.0 {
                    sum += area * self.reflectance[j as usize * self.width_texels as usize + i as usize];
                    covered += area;
                }
                i += 1.0;
            }
            j += 1.0;
        }
        let outside = (total - covered).max(0.0);
        (sum + outside * self.background_reflectance) / total
    }

    fn texel_or_background(&self, i: f64, j: f64) -> f64 {
        if i >= 0.0 && j >= 0.0 && i < self.width_texels as f64 && j < self.height_texels as f64 {
            self.reflectance[j as usize * self.width_texels as usize + i as usize]
        } else {
            self.background_reflectance
        }
    }
}
