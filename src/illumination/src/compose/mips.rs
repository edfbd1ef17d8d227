//! The probe's mip chain as the shader sees it (RGBA f32 texels, level 0 the probe),
//! and the trilinear sample both sides compute by hand — texel loads, not a hardware
//! sampler, so the result does not depend on a GPU's filtering precision.
//!
//! `lod = max(0, ½ log2(Ω / Ω₀(row)))` with `Ω` the projector pixel's solid angle and
//! `Ω₀` the exact solid angle of a level-0 texel in the row that `v` falls in, clamped
//! to the last level; per level a bilinear sample with texel centres at
//! `((i + ½)/w, (j + ½)/h)`, u wrapping, v clamped to the edge; linear between
//! `⌊lod⌋` and `⌊lod⌋ + 1`. The same formula as `PrefilteredProbe::average` in
//! vilcap-scene, in f32.

use super::direction::row_solid_angle_sr_f32;

#[derive(Debug, Clone, PartialEq)]
pub struct MipLevel {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<[f32; 4]>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ProbeMips {
    pub levels: Vec<MipLevel>,
}

impl ProbeMips {
    /// From a prefiltered probe's levels (vilcap-scene's mip chain).
    pub fn from_prefiltered(probe: &vilcap_scene::probe::PrefilteredProbe) -> ProbeMips {
        ProbeMips { levels: probe.levels().iter().map(|(w, h, rgba)| MipLevel { width: *w as u32, height: *h as u32, rgba: rgba.clone() }).collect() }
    }

    /// The level of detail for a pixel of solid angle `pixel_sr` at lat-long `v`.
    pub fn lod(&self, v: f32, pixel_sr: f32) -> f32 {
        let base = &self.levels[0];
        let row = ((v * base.height as f32) as u32).min(base.height - 1);
        let texel_sr = row_solid_angle_sr_f32(row, base.width, base.height);
        let lod = 0.5 * (pixel_sr / texel_sr).log2();
        lod.clamp(0.0, (self.levels.len() - 1) as f32)
    }

    fn bilinear(&self, level: usize, u: f32, v: f32) -> [f32; 3] {
        let l = &self.levels[level];
        let (w, h) = (l.width as i32, l.height as i32);
        let x = u * w as f32 - 0.5;
        let y = v * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i32, y0 as i32);
        let texel = |xi: i32, yi: i32| -> [f32; 4] {
            let xi = xi.rem_euclid(w);
            let yi = yi.clamp(0, h - 1);
            l.rgba[(yi * w + xi) as usize]
        };
        let (a, b, c, d) = (texel(x0, y0), texel(x0 + 1, y0), texel(x0, y0 + 1), texel(x0 + 1, y0 + 1));
        let mut out = [0f32; 3];
        for i in 0..3 {
            let top = a[i] + (b[i] - a[i]) * fx;
            let bottom = c[i] + (d[i] - c[i]) * fx;
            out[i] = top + (bottom - top) * fy;
        }
        out
    }

    /// The probe averaged over `pixel_sr` around the direction at `(u, v)`.
    pub fn sample(&self, u: f32, v: f32, pixel_sr: f32) -> [f32; 3] {
        let lod = self.lod(v, pixel_sr);
        let lo = lod.floor();
        let frac = lod - lo;
        let lo = lo as usize;
        let a = self.bilinear(lo, u, v);
        if frac == 0.0 || lo + 1 >= self.levels.len() {
            return a;
        }
        let b = self.bilinear(lo + 1, u, v);
        [a[0] + (b[0] - a[0]) * frac, a[1] + (b[1] - a[1]) * frac, a[2] + (b[2] - a[2]) * frac]
    }
}
