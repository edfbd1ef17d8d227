//! Prefiltering: a projector pixel shows the probe averaged over the solid angle it
//! subtends. [`PrefilteredProbe`] holds the probe's mip chain (mip_chain.rs) and
//! averages it exactly as a GPU trilinear sampler reads it, so that a WGSL shader that
//! samples the uploaded levels with an explicit lod matches [`PrefilteredProbe::average`]:
//!
//! ```text
//! (u, v)  = uv_from_direction(d)                       (convention.rs)
//! row₀    = clamp(⌊v · h₀⌋, 0, h₀ − 1)
//! Ω₀(v)   = texel_solid_angle_sr(row₀, w₀, h₀)          (level 0's texel at that v)
//! lod     = min(max(0, ½ · log₂(Ω / Ω₀(v))), levels − 1)  (NaN or Ω ≤ 0: lod = 0)
//! L(lod)  = (1 − f) · bilinear(⌊lod⌋) + f · bilinear(⌊lod⌋ + 1),   f = lod − ⌊lod⌋
//!           (just bilinear(⌊lod⌋) when f = 0, i.e. always at the last level)
//! bilinear(k) at (u, v) on a w × h level, texel centres at ((i + 0.5)/w, (j + 0.5)/h):
//!   x = u·w − 0.5, y = v·h − 0.5, i = ⌊x⌋, j = ⌊y⌋, a = x − i, b = y − j
//!   columns i, i+1 taken mod w (Repeat); rows j, j+1 clamped to [0, h − 1] (ClampToEdge)
//!   (1−a)(1−b) T[j][i] + a(1−b) T[j][i+1] + (1−a) b T[j+1][i] + a b T[j+1][i+1]
//! ```
//!
//! ½ log₂ because each level has a quarter of the texels: a level-k texel near the
//! equator subtends 4ᵏ Ω₀. In WGSL: a sampler with addressModeU "repeat",
//! addressModeV "clamp-to-edge", mag/min/mipmap filters "linear", and
//! `textureSampleLevel(probe, probe_sampler, vec2(u, v), lod)` with the lod above.
//! A GPU computes the weights a, b, f in reduced fixed point (8 bits of sub-texel
//! precision is common), so a shader agrees with this to that precision, not bit for
//! bit. Rgba32Float textures are filterable only with the "float32-filterable"
//! feature; Rgba16Float (≤ 65504) is always filterable.

use super::convention::{texel_solid_angle_sr, uv_from_direction};
use super::latlong::LatLongProbe;
use super::mip_chain::{next_level, MipLevel};

#[derive(Debug, Clone, PartialEq)]
pub struct PrefilteredProbe {
    levels: Vec<MipLevel>,
}

impl PrefilteredProbe {
    /// The mip chain of `probe`, down to 1 × 1 (⌊log₂ max(w, h)⌋ + 1 levels).
    pub fn new(probe: &LatLongProbe) -> PrefilteredProbe {
        let base = probe.rgb().iter().map(|t| [t[0], t[1], t[2], 1.0]).collect();
        let mut levels = vec![(probe.width(), probe.height(), base)];
        while let Some(next) = levels.last().and_then(next_level) {
            levels.push(next);
        }
        PrefilteredProbe { levels }
    }

    /// The levels for GPU upload: (width, height, RGBA row-major, alpha 1); level 0 is
    /// the probe, row 0 the zenith.
    pub fn levels(&self) -> &[MipLevel] {
        &self.levels
    }

    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// The lod the formula of the module note gives at `v` for `solid_angle_sr`.
    pub fn lod(&self, v: f64, solid_angle_sr: f64) -> f64 {
        let (w0, h0) = (self.levels[0].0, self.levels[0].1);
        let row0 = ((v * h0 as f64).floor().max(0.0) as usize).min(h0 - 1);
        let lod = 0.5 * (solid_angle_sr / texel_solid_angle_sr(row0, w0, h0)).log2();
        // NaN comes from Ω NaN, −∞ from Ω = 0; a GPU clamps both to level 0 too.
        if lod.is_nan() || lod <= 0.0 {
            0.0
        } else {
            lod.min((self.levels.len() - 1) as f64)
        }
    }

    /// Bilinear on one level, Repeat in u, ClampToEdge in v. `level` past the last is
    /// the last.
    pub fn sample_level(&self, level: usize, u: f64, v: f64) -> [f64; 3] {
        let (w, h, texels) = &self.levels[level.min(self.levels.len() - 1)];
        let (w, h) = (*w, *h);
        let x = u * w as f64 - 0.5;
        let y = v * h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (a, b) = (x - x0, y - y0);
        let col0 = (x0 as i64).rem_euclid(w as i64) as usize;
        let col1 = (col0 + 1) % w;
        let row_at = |r: f64| (r.max(0.0) as usize).min(h - 1);
        let (row0, row1) = (row_at(y0), row_at(y0 + 1.0));
        let t = |r: usize, c: usize| texels[r * w + c];
        let mut out = [0.0; 3];
        for (ch, value) in out.iter_mut().enumerate() {
            *value = (1.0 - a) * (1.0 - b) * t(row0, col0)[ch] as f64
                + a * (1.0 - b) * t(row0, col1)[ch] as f64
                + (1.0 - a) * b * t(row1, col0)[ch] as f64
                + a * b * t(row1, col1)[ch] as f64;
        }
        out
    }

    /// The trilinear average at (u, v) over `solid_angle_sr` (module note).
    pub fn average_uv(&self, u: f64, v: f64, solid_angle_sr: f64) -> [f64; 3] {
        let lod = self.lod(v, solid_angle_sr);
        let level = lod.floor();
        let f = lod - level;
        let near = self.sample_level(level as usize, u, v);
        if f == 0.0 {
            return near;
        }
        let far = self.sample_level(level as usize + 1, u, v);
        [0, 1, 2].map(|c| (1.0 - f) * near[c] + f * far[c])
    }

    /// The probe averaged over `solid_angle_sr` around probe-frame direction
    /// `direction_probe`; `None` for a zero or non-finite direction.
    pub fn average(&self, direction_probe: [f64; 3], solid_angle_sr: f64) -> Option<[f64; 3]> {
        let (u, v) = uv_from_direction(direction_probe)?;
        Some(self.average_uv(u, v, solid_angle_sr))
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::probe::convention::direction_from_uv;

    fn rel_close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|c| (a[c] - b[c]).abs() <= tol * b[c].abs().max(1e-30))
    }

    fn level_integral(level: &MipLevel) -> [f64; 3] {
        let (w, h, texels) = (level.0, level.1, &level.2);
        let mut total = [0.0; 3];
        for (i, t) in texels.iter().enumerate() {
            let omega = texel_solid_angle_sr(i / w, w, h);
            for c in 0..3 {
                total[c] += t[c] as f64 * omega;
            }
        }
        total
    }

    fn patterned(width: usize) -> LatLongProbe {
        LatLongProbe::from_fn(width, width / 2, |d| {
            [1.0 + d[0] * d[1] * 3.0 + d[2].powi(3), 2.0 + (5.0 * d[0]).sin(), 0.1 + d[2] * d[2]]
        })
        .expect("shape")
    }

    #[test]
    fn level_sizes_halve_down_to_one_texel_and_keep_the_integral() {
        for (width, want_sizes) in [
            (16, vec![(16, 8), (8, 4), (4, 2), (2, 1), (1, 1)]),
            (14, vec![(14, 7), (7, 3), (3, 1), (1, 1)]),
        ] {
            let probe = patterned(width);
            let pre = PrefilteredProbe::new(&probe);
            let sizes: Vec<_> = pre.levels().iter().map(|l| (l.0, l.1)).collect();
            assert_eq!(sizes, want_sizes);
            assert_eq!(pre.level_count(), (width as f64).log2().floor() as usize + 1);
            let want = probe.sphere_integral();
            for level in pre.levels() {
                assert!(level.2.iter().all(|t| t[3] == 1.0));
                let got = level_integral(level);
                assert!(rel_close(got, want, 1e-6), "{}x{}: {got:?} vs {want:?}", level.0, level.1);
            }
        }
    }

    #[test]
    fn an_even_level_is_the_solid_angle_weighted_two_by_two_box() {
        let probe = patterned(16);
        let pre = PrefilteredProbe::new(&probe);
        let (w, h) = (16, 8);
        for (row, col) in [(0, 0), (1, 5), (3, 7)] {
            let mut sum = [0.0; 3];
            let mut weight = 0.0;
            for r in [2 * row, 2 * row + 1] {
                let omega = texel_solid_angle_sr(r, w, h);
                for c in [2 * col, 2 * col + 1] {
                    let t = probe.texel(r, c).expect("texel");
                    for ch in 0..3 {
                        sum[ch] += t[ch] as f64 * omega;
                    }
                    weight += omega;
                }
            }
            let got = pre.levels()[1].2[row * 8 + col];
            let got = [got[0] as f64, got[1] as f64, got[2] as f64];
            assert!(rel_close(got, sum.map(|s| s / weight), 1e-6), "({row},{col})");
        }
    }

    #[test]
    fn a_constant_probe_averages_to_the_constant_at_any_lod() {
        let value = [3.5f32, 0.25, 1.0e4];
        let pre = PrefilteredProbe::new(&LatLongProbe::constant(64, 32, value).expect("shape"));
        let want = value.map(f64::from);
        for (u, v) in [(0.0, 0.0), (0.3, 0.5), (0.999, 0.01), (0.5, 1.0), (-0.2, 0.7)] {
            for omega in [0.0, 1e-9, 1e-3, 0.05, 0.3, 2.0, 4.0 * PI, 1e3, f64::NAN] {
                let got = pre.average_uv(u, v, omega);
                assert!(rel_close(got, want, 1e-6), "({u},{v}) Ω {omega}: {got:?}");
            }
        }
    }

    #[test]
    fn lod_is_the_documented_formula() {
        let pre = PrefilteredProbe::new(&patterned(64));
        let (w0, h0) = (64.0f64, 32.0f64);
        for v in [0.0, 0.01, 0.26, 0.5, 0.77, 1.0] {
            // Ω₀ from the closed form, written out here rather than borrowed.
            let row = (v * h0).floor().min(h0 - 1.0);
            let omega0 = 2.0 * PI / w0 * ((PI * row / h0).cos() - (PI * (row + 1.0) / h0).cos());
            for omega in [omega0 * 0.5, omega0, omega0 * 3.0, omega0 * 64.0, omega0 * 1e6] {
                let want = (0.5 * (omega / omega0).log2()).clamp(0.0, 6.0);
                let got = pre.lod(v, omega);
                assert!((got - want).abs() < 1e-12, "v {v} Ω {omega}: {got} vs {want}");
            }
        }
        assert_eq!(pre.lod(0.5, -1.0), 0.0);
        assert_eq!(pre.lod(0.5, f64::NAN), 0.0);
    }

    #[test]
    fn trilinear_blends_the_two_levels_around_the_lod() {
        let probe = patterned(64);
        let pre = PrefilteredProbe::new(&probe);
        let (u, v) = (0.37, 0.61);
        let row = (v * 32.0) as usize;
        let omega0 = texel_solid_angle_sr(row, 64, 32);
        // Below one texel: level 0's bilinear, which is LatLongProbe's own lookup.
        let got = pre.average_uv(u, v, omega0 * 0.25);
        assert!(rel_close(got, probe.lookup_uv(u, v), 1e-6), "{got:?}");
        for k in 0..5 {
            let at_k = pre.average_uv(u, v, omega0 * 4f64.powi(k));
            assert!(rel_close(at_k, pre.sample_level(k as usize, u, v), 1e-12), "lod {k}");
            let half = pre.average_uv(u, v, omega0 * 4f64.powf(k as f64 + 0.5));
            let (a, b) = (pre.sample_level(k as usize, u, v), pre.sample_level(k as usize + 1, u, v));
            assert!(rel_close(half, [0, 1, 2].map(|c| 0.5 * (a[c] + b[c])), 1e-9), "lod {k}.5");
        }
        // Clamped to the last level (1 × 1: the probe's mean over the sphere).
        let last = pre.average_uv(u, v, 1e9);
        let mean = probe.sphere_integral().map(|x| x / (4.0 * PI));
        assert!(rel_close(last, mean, 1e-5), "{last:?} vs {mean:?}");
    }

    #[test]
    fn u_repeats_and_v_clamps_to_the_edge() {
        let pre = PrefilteredProbe::new(&patterned(32));
        for level in 0..pre.level_count() {
            let a = pre.sample_level(level, 0.999, 0.4);
            let b = pre.sample_level(level, -0.001, 0.4);
            assert!(rel_close(a, b, 1e-9), "level {level}");
            // Above the first texel centre in v the first row is returned unchanged.
            let top = pre.sample_level(level, 0.25, 0.0);
            let (w, h, _) = pre.levels()[level];
            let first_row = pre.sample_level(level, 0.25, 0.5 / h as f64);
            assert!(rel_close(top, first_row, 1e-12), "level {level} ({w}x{h})");
        }
    }

    #[test]
    fn a_large_solid_angle_approaches_the_true_cone_average() {
        // L = a + b·d is linear, so its exact average over a cone of half-angle α about
        // s is a + b·s (1 + cos α)/2. Errors are measured against the probe's variation
        // |b| (the constant part is exact). A box mip read bilinearly is wider than the
        // cone of the same solid angle, so the error grows with α; a quarter of the
        // solid angle (lod − 1) matches the cone far better (docs/probes.md).
        let (a, b) = ([2.0, 1.0, 1.5], [[0.8, 0.3, -0.5], [0.0, 0.9, 0.2], [-0.6, 0.1, 1.0]]);
        let radiance = |d: [f64; 3]| [0, 1, 2].map(|c| a[c] + b[c][0] * d[0] + b[c][1] * d[1] + b[c][2] * d[2]);
        let probe = LatLongProbe::from_fn(512, 256, radiance).expect("shape");
        let pre = PrefilteredProbe::new(&probe);
        // (half-angle, allowed error at Ω, allowed error at Ω/4), errors in units of |b|.
        for (half_angle_rad, tol, tol_quarter) in [(0.1f64, 0.02, 0.002), (0.25, 0.07, 0.005), (0.5, 0.2, 0.02)] {
            let omega = 2.0 * PI * (1.0 - half_angle_rad.cos());
            let shrink = (1.0 + half_angle_rad.cos()) / 2.0;
            for (u, v) in [(0.5, 0.5), (0.3, 0.4), (0.8, 0.62), (0.05, 0.45)] {
                let s = direction_from_uv(u, v);
                let want = radiance(s.map(|x| x * shrink));
                let got = pre.average(s, omega).expect("direction");
                let quarter = pre.average(s, omega / 4.0).expect("direction");
                for c in 0..3 {
                    let variation = (b[c][0].powi(2) + b[c][1].powi(2) + b[c][2].powi(2)).sqrt();
                    let err = (got[c] - want[c]).abs() / variation;
                    let err_quarter = (quarter[c] - want[c]).abs() / variation;
                    assert!(err < tol, "α {half_angle_rad} at ({u},{v}) channel {c}: {err}");
                    assert!(err_quarter < tol_quarter, "α {half_angle_rad} Ω/4 at ({u},{v}) channel {c}: {err_quarter}");
                }
            }
        }
    }
}
