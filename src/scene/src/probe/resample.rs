//! Any layout → the one lat-long probe, by supersampled resampling that keeps the
//! sphere integral.
//!
//! The source is reconstructed bilinearly between pixel centres, each layout within
//! its own pixels (see `bilinear`): every pixel's weight then integrates to exactly
//! one pixel of image area, so the reconstruction carries each pixel's L·Ω. Each
//! output texel is the mean of S_θ × S_φ samples of it at directions stratified in
//! (cos θ, φ): cells of equal solid angle tiling the texel, each sampled at its centre.
//! So the output texel is the solid-angle average of the reconstruction over the
//! texel, and Σ L·Ω over the output is a midpoint-rule integral of it over the sphere.
//!
//! The sample counts are chosen per texel from the source's local pixel spacing δ
//! (layout.rs; √(pixel solid angle) for the Debevec layouts) at the texel's centre and
//! corners: S = ⌈K · texel extent / δ⌉ along θ (extent π/h) and along φ (extent
//! 2π/w · sin θ, largest over the texel), each clamped to [2, 64], with K = 4 samples
//! across a source pixel. Measured (tests): a single hot source pixel keeps its energy
//! within 2 % in every layout (1.1 % worst seen), a smooth probe (a lobe exp(3 d·a)
//! included) its sphere integral within 2e-4 (5e-5 worst seen). Rows are shared
//! among threads; the result does not depend on how many.

use std::f64::consts::PI;

use super::convention::direction_from_uv;
use super::error::{ProbeError, ProbeResult};
use super::hdr_image::HdrImage;
use super::latlong::LatLongProbe;
use super::layout::ProbeLayout;

const MAX_SAMPLES_PER_AXIS: usize = 64;
const SAMPLES_PER_SOURCE_PIXEL: f64 = 4.0;

impl ProbeLayout {
    /// The image (in this layout) as a `width_px × width_px/2` lat-long probe.
    /// `width_px` must be even and ≥ 2. A lat-long image of that width is returned as
    /// it is. Values are not checked: sanitize first (load_probe does), or a NaN
    /// spreads to every texel that samples it.
    pub fn to_latlong(self, image: &HdrImage, width_px: usize) -> ProbeResult<LatLongProbe> {
        self.check_shape(image.width(), image.height())?;
        if width_px < 2 || !width_px.is_multiple_of(2) {
            return Err(ProbeError::InvalidParameter(format!(
                "lat-long width {width_px}: must be even and at least 2"
            )));
        }
        if self == ProbeLayout::LatLong && width_px == image.width() {
            return LatLongProbe::new(image.width(), image.height(), image.rgb().to_vec());
        }
        let height_px = width_px / 2;
        let mut rgb = vec![[0.0f32; 3]; width_px * height_px];
        // Texels are independent: bands of rows go to threads; the result does not
        // depend on how many.
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(height_px);
        let rows_per_band = height_px.div_ceil(threads);
        std::thread::scope(|scope| {
            for (band, texels) in rgb.chunks_mut(rows_per_band * width_px).enumerate() {
                scope.spawn(move || {
                    for (i, texel) in texels.iter_mut().enumerate() {
                        let (row, col) = (band * rows_per_band + i / width_px, i % width_px);
                        *texel = self.texel_average(image, row, col, width_px, height_px);
                    }
                });
            }
        });
        LatLongProbe::new(width_px, height_px, rgb)
    }

    fn texel_average(self, image: &HdrImage, row: usize, col: usize, width_px: usize, height_px: usize) -> [f32; 3] {
        let (theta_top_rad, theta_bottom_rad) =
            (PI * row as f64 / height_px as f64, PI * (row + 1) as f64 / height_px as f64);
        let (cos_top, cos_bottom) = (theta_top_rad.cos(), theta_bottom_rad.cos());
        let phi_left_rad = 2.0 * PI * col as f64 / width_px as f64 - PI;
        let phi_width_rad = 2.0 * PI / width_px as f64;

        // The source's finest spacing over the texel (centre and corners).
        let (mut delta_theta, mut delta_phi) = (f64::INFINITY, f64::INFINITY);
        for (du, dv) in [(0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let d = direction_from_uv((col as f64 + du) / width_px as f64, (row as f64 + dv) / height_px as f64);
            let (t, p) = self.local_pixel_extent_rad(d, image.width(), image.height());
            delta_theta = delta_theta.min(t);
            delta_phi = delta_phi.min(p);
        }
        let widest_sin = if theta_top_rad < PI / 2.0 && theta_bottom_rad > PI / 2.0 {
            1.0
        } else {
            theta_top_rad.sin().max(theta_bottom_rad.sin())
        };
        let count = |extent: f64, delta: f64| {
            let n = (SAMPLES_PER_SOURCE_PIXEL * extent / delta).ceil();
            if n.is_finite() {
                (n as usize).clamp(2, MAX_SAMPLES_PER_AXIS)
            } else {
                MAX_SAMPLES_PER_AXIS
            }
        };
        let n_theta = count(PI / height_px as f64, delta_theta);
        let n_phi = count(phi_width_rad * widest_sin, delta_phi);

        let mut phi_table = [(0.0f64, 0.0f64); MAX_SAMPLES_PER_AXIS];
        for (j, entry) in phi_table.iter_mut().take(n_phi).enumerate() {
            *entry = (phi_left_rad + phi_width_rad * (j as f64 + 0.5) / n_phi as f64).sin_cos();
        }
        let mut sum = [0.0f64; 3];
        for i in 0..n_theta {
            let cos_theta = cos_top + (cos_bottom - cos_top) * (i as f64 + 0.5) / n_theta as f64;
            let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
            for &(sin_phi, cos_phi) in &phi_table[..n_phi] {
                let px = self.bilinear(image, [sin_theta * cos_phi, sin_theta * sin_phi, cos_theta]);
                for ch in 0..3 {
                    sum[ch] += px[ch];
                }
            }
        }
        let n = (n_theta * n_phi) as f64;
        sum.map(|s| (s / n) as f32)
    }

    /// The source, reconstructed bilinearly between pixel centres, toward unit
    /// direction `d`. Each layout keeps to its own pixels: lat-long wraps in u and
    /// clamps in v (as LatLongProbe::lookup_uv); an angular map clamps at the image
    /// border (so within a pixel of the rim it reads pixels whose centres lie just
    /// outside the disc); a cross clamps to the face the direction is on, never
    /// reading a neighbouring cell. Clamped or not, every pixel's weight integrates to
    /// exactly one pixel of image area, so the reconstruction keeps Σ L · area.
    fn bilinear(self, image: &HdrImage, d: [f64; 3]) -> [f64; 3] {
        let (w, h) = (image.width(), image.height());
        let ((s, t), x_range, y_range) = match (self, self.cross()) {
            (_, Some(cross)) => {
                let (fa, fb, (cell_col, cell_row)) = cross.face_coordinates(d);
                let (cols, rows) = cross.cells();
                let face = h / rows;
                (
                    (
                        (cell_col as f64 + (fa + 1.0) / 2.0) / cols as f64,
                        (cell_row as f64 + (fb + 1.0) / 2.0) / rows as f64,
                    ),
                    Some((cell_col * face, cell_col * face + face - 1)),
                    (cell_row * face, cell_row * face + face - 1),
                )
            }
            (ProbeLayout::LatLong, _) => (self.image_from_direction(d).unwrap_or((0.5, 0.5)), None, (0, h - 1)),
            _ => (self.image_from_direction(d).unwrap_or((0.5, 0.5)), Some((0, w - 1)), (0, h - 1)),
        };
        // Continuous pixel coordinates with pixel centres on the integers.
        let (x, y) = (s * w as f64 - 0.5, t * h as f64 - 0.5);
        let (col0, col1, a) = match x_range {
            // Wrapping: the seam u = 0 is no edge of the world.
            None => {
                let x0 = x.floor();
                let col0 = (x0 as i64).rem_euclid(w as i64) as usize;
                (col0, (col0 + 1) % w, x - x0)
            }
            Some(range) => clamped_pair(x, range),
        };
        let (row0, row1, b) = clamped_pair(y, y_range);
        let at = |r: usize, c: usize| image.rgb()[r * w + c];
        [0, 1, 2].map(|ch| {
            let top = (1.0 - a) * at(row0, col0)[ch] as f64 + a * at(row0, col1)[ch] as f64;
            let bottom = (1.0 - a) * at(row1, col0)[ch] as f64 + a * at(row1, col1)[ch] as f64;
            (1.0 - b) * top + b * bottom
        })
    }
}

/// The two pixel indices around continuous coordinate `x` clamped to [lo, hi], and the
/// weight of the second.
fn clamped_pair(x: f64, (lo, hi): (usize, usize)) -> (usize, usize, f64) {
    let x = x.clamp(lo as f64, hi as f64);
    let i0 = (x.floor() as usize).min(hi);
    ((i0), (i0 + 1).min(hi), x - i0 as f64)
}
