//! A lat-long (equirectangular) HDR probe in the convention of convention.rs: linear
//! RGB radiance, row-major, row 0 at the zenith, 2:1. Lookups are bilinear between texel
//! centres, wrapping in u (the −x seam is not an edge of the world) and clamping in v
//! (the first and last rows stand for the poles).

use super::convention::{texel_direction, texel_solid_angle_sr, uv_from_direction};
use super::error::{ProbeError, ProbeResult};
use super::texel_check::TexelReport;

#[derive(Debug, Clone, PartialEq)]
pub struct LatLongProbe {
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
}

impl LatLongProbe {
    /// `rgb` row-major, `width × height` texels; width must be 2 × height (the only
    /// shape whose texels are square in (φ, θ)). Values are not checked here: call
    /// [`Self::validate`] or [`Self::sanitize`].
    pub fn new(width: usize, height: usize, rgb: Vec<[f32; 3]>) -> ProbeResult<Self> {
        let shape_err = |reason: String| ProbeError::Shape { width, height, reason };
        if height == 0 {
            return Err(shape_err("a probe needs at least one row".into()));
        }
        if width != 2 * height {
            return Err(shape_err(format!(
                "a lat-long probe is 2:1, so width must be {}",
                2 * height
            )));
        }
        if rgb.len() != width * height {
            return Err(shape_err(format!(
                "{} texels given, {} needed",
                rgb.len(),
                width * height
            )));
        }
        Ok(LatLongProbe { width, height, rgb })
    }

    /// A probe of one colour everywhere.
    pub fn constant(width: usize, height: usize, value: [f32; 3]) -> ProbeResult<Self> {
        Self::new(width, height, vec![value; width * height])
    }

    /// A probe whose texels are `radiance(direction of the texel centre)`.
    pub fn from_fn(
        width: usize,
        height: usize,
        mut radiance: impl FnMut([f64; 3]) -> [f64; 3],
    ) -> ProbeResult<Self> {
        let mut rgb = Vec::with_capacity(width * height);
        for row in 0..height {
            for col in 0..width {
                let l = radiance(texel_direction(row, col, width, height));
                rgb.push([l[0] as f32, l[1] as f32, l[2] as f32]);
            }
        }
        Self::new(width, height, rgb)
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn rgb(&self) -> &[[f32; 3]] {
        &self.rgb
    }

    /// Mutable texels; the shape cannot change through this.
    pub fn rgb_mut(&mut self) -> &mut [[f32; 3]] {
        &mut self.rgb
    }

    pub fn texel(&self, row: usize, col: usize) -> Option<[f32; 3]> {
        if row < self.height && col < self.width {
            Some(self.rgb[row * self.width + col])
        } else {
            None
        }
    }

    /// Counts of NaN, infinite and negative values (see texel_check.rs).
    pub fn texel_report(&self) -> TexelReport {
        TexelReport::scan(&self.rgb, self.width)
    }

    /// `Ok` if every texel is finite and non-negative; otherwise the report, with
    /// `source_name` (a file name, or what made the probe) in the error.
    pub fn validate(&self, source_name: &str) -> ProbeResult<()> {
        let report = self.texel_report();
        if report.is_clean() {
            Ok(())
        } else {
            Err(ProbeError::BadTexels {
                source_name: source_name.to_string(),
                report: Box::new(report),
            })
        }
    }

    /// Replaces every NaN, infinite and negative channel value by 0 and returns what
    /// was replaced; the caller must log or show the report.
    #[must_use = "the report says what was replaced; it must be shown, not dropped"]
    pub fn sanitize(&mut self) -> TexelReport {
        let report = self.texel_report();
        for texel in &mut self.rgb {
            for value in texel.iter_mut() {
                if !value.is_finite() || *value < 0.0 {
                    *value = 0.0;
                }
            }
        }
        report
    }

    /// The probe mirrored left–right (u → 1 − u): converts to and from Blender's
    /// equirectangular convention (see convention.rs).
    pub fn flipped_u(&self) -> LatLongProbe {
        let mut rgb = self.rgb.clone();
        for row in rgb.chunks_mut(self.width) {
            row.reverse();
        }
        LatLongProbe { width: self.width, height: self.height, rgb }
    }

    /// Bilinear radiance toward probe-frame direction `d`; `None` for a zero or
    /// non-finite direction.
    pub fn lookup(&self, d: [f64; 3]) -> Option<[f64; 3]> {
        let (u, v) = uv_from_direction(d)?;
        Some(self.lookup_uv(u, v))
    }

    /// Bilinear radiance at (u, v): u wraps, v clamps to the centres of the first and
    /// last rows.
    pub fn lookup_uv(&self, u: f64, v: f64) -> [f64; 3] {
        let (w, h) = (self.width as f64, self.height as f64);
        // Continuous texel coordinates with texel centres on the integers.
        let x = u.rem_euclid(1.0) * w - 0.5;
        let y = (v * h - 0.5).clamp(0.0, h - 1.0);
        let x0 = x.floor();
        let y0 = y.floor();
        let (tx, ty) = (x - x0, y - y0);
        let col0 = (x0 as i64).rem_euclid(self.width as i64) as usize;
        let col1 = (col0 + 1) % self.width;
        let row0 = y0 as usize;
        let row1 = (row0 + 1).min(self.height - 1);
        let at = |r: usize, c: usize| self.rgb[r * self.width + c];
        let mut out = [0.0; 3];
        for (ch, value) in out.iter_mut().enumerate() {
            let top = (1.0 - tx) * at(row0, col0)[ch] as f64 + tx * at(row0, col1)[ch] as f64;
            let bottom = (1.0 - tx) * at(row1, col0)[ch] as f64 + tx * at(row1, col1)[ch] as f64;
            *value = (1.0 - ty) * top + ty * bottom;
        }
        out
    }

    /// ∫ L dω over the sphere, per channel, as Σ L·Ω over texels (exact texel solid
    /// angles; the texel value is taken as its average radiance).
    pub fn sphere_integral(&self) -> [f64; 3] {
        self.weighted_sum(|_| 1.0)
    }

    /// Irradiance on a surface with unit normal `n` (probe frame) under this probe as
    /// distant light: Σ L · max(0, n·d) · Ω with d the texel centre's direction.
    pub fn irradiance(&self, n: [f64; 3]) -> [f64; 3] {
        self.weighted_sum(|d| (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]).max(0.0))
    }

    fn weighted_sum(&self, weight: impl Fn([f64; 3]) -> f64) -> [f64; 3] {
        let mut total = [0.0f64; 3];
        for row in 0..self.height {
            let omega_sr = texel_solid_angle_sr(row, self.width, self.height);
            for col in 0..self.width {
                let wgt = weight(texel_direction(row, col, self.width, self.height)) * omega_sr;
                let l = self.rgb[row * self.width + col];
                for ch in 0..3 {
                    total[ch] += l[ch] as f64 * wgt;
                }
            }
        }
        total
    }
}
