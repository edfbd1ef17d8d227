//! The screen's flat field `G(p)` through the mirrored sphere (image-formation.md "The
//! screen as the light"): the radiance the screen sends toward the object, per projector
//! pixel, up to one constant.
//!
//! **Why through the sphere.** The screen is not assumed Lambertian: a camera looking at
//! the screen would measure its radiance toward the camera, not toward the object. The
//! sphere sits at the object's place, so what it mirrors into the camera is the screen's
//! radiance toward the object.
//!
//! **A mirror conserves radiance.** A camera pixel whose whole footprint (and the PSF's
//! reach around it) falls inside the image of a uniformly lit block reads `F(θ) · L_s`,
//! whatever the sphere's local magnification: `F` the sphere's Fresnel reflectance at the
//! incidence θ of that pixel's ray, `L_s` the block's screen radiance. So each block is
//! measured by the mean of its image's *core* (`block_signal`): the pixels above half
//! the blob's height over its own background (the image's extent: a blurred edge crosses
//! half height where the sharp one was), then eroded by `edge_margin_px` on every side
//! so that no core pixel is within the PSF's reach of the edge. A block whose core has
//! fewer than `min_core_pixels` (9: 3 × 3 camera pixels) is left out and counted: its
//! image is too small to hold a pixel that sees only the block.
//!
//! **The Fresnel correction.** Each block's signal is divided by `F(θ)` at its
//! centroid's incidence on the sphere (from the sphere's pose, the camera's model), for
//! the sphere's material (`SphereMaterial`: n + ik, exact unpolarised Fresnel; a
//! conductor, or a dielectric with k = 0). Chrome's `F` (n 3.1, k 3.3) falls by 0.2 %
//! from 0° to 30°, 0.7 % to 40°, 3.7 % to 60° and 6 % to 70° (its p-polarised
//! minimum), then rises to 1 at grazing: left in, it would be a smooth error of that
//! size in `G`. Blocks beyond the rim rule (`max_incidence_rad`, 75° as for the rays)
//! are masked: there `F` turns steeply and the image is compressed toward the limb.
//!
//! **The map.** `log G` is fitted over the used blocks as a polynomial of total degree
//! `degree` (3 by default: 10 terms) in the projector's coordinates: `G` of a pinhole
//! projector on a plane is a smooth rational function (the footprint area's fall-off
//! and keystone) times the screen's reflectance; a low-order fit in `log` keeps `G`
//! positive and averages each block's own noise and the screen's texture at the
//! block's scale over all blocks, where interpolating would copy them into the map.
//! Texture finer than the block spacing is not in the map (nothing measured it). Blocks
//! off the fit by more than `outlier_factor` × the median residual (and
//! `outlier_floor_rel`) are dropped and the fit redone. The map is normalised to mean 1
//! over the rectangle the used blocks span (plus `extent_margin_px`); outside it each
//! pixel holds the nearest value of that rectangle's edge (nothing was measured there:
//! an honest constant, not a polynomial's extrapolation).

use super::blobs::MonoImage;
use super::{ray_camera, reflect};
use crate::error::CalibrateError;
use nalgebra::{Complex, DMatrix, DVector, Point3};
use vilcap_scene::calibration::{CameraIntrinsics, FlatField};

/// A block's core must hold this many camera pixels (3 × 3).
pub const MIN_CORE_PIXELS: usize = 9;

/// The sphere's surface: complex index of refraction `eta + i kappa` (in the camera
/// channel measured). `kappa = 0` is a dielectric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereMaterial {
    pub eta: f64,
    pub kappa: f64,
}

impl SphereMaterial {
    /// Polished chromium near 540 nm (rounded handbook values; a camera's green channel).
    pub const CHROME_GREEN: SphereMaterial = SphereMaterial { eta: 3.1, kappa: 3.3 };

    pub fn validate(&self) -> Result<(), CalibrateError> {
        if !(self.eta.is_finite() && self.eta > 0.0 && self.kappa.is_finite() && self.kappa >= 0.0) {
            return Err(CalibrateError::invalid("material", format!("n = {}, k = {}: n must be positive and k ≥ 0, both finite", self.eta, self.kappa)));
        }
        Ok(())
    }

    /// The unpolarised reflectance at incidence cosine `cos_i` (from air).
    pub fn fresnel(&self, cos_i: f64) -> f64 {
        fresnel_reflectance(cos_i, self.eta, self.kappa)
    }
}

/// Unpolarised Fresnel reflectance from air onto a medium of complex index
/// `eta + i kappa` at incidence cosine `cos_i`: `(|r_s|² + |r_p|²) / 2` with
/// `r_s = (cos i − w) / (cos i + w)`, `r_p = (ñ² cos i − w) / (ñ² cos i + w)`,
/// `w = √(ñ² − sin² i)` (principal root: the transmitted wave decays into the metal).
/// 1 at grazing incidence; `((n − 1)² + k²) / ((n + 1)² + k²)` at normal incidence.
pub fn fresnel_reflectance(cos_i: f64, eta: f64, kappa: f64) -> f64 {
    let c = cos_i.clamp(0.0, 1.0);
    let n = Complex::new(eta, kappa);
    let n2 = n * n;
    let w = (n2 - Complex::new(1.0 - c * c, 0.0)).sqrt();
    let rs = (Complex::new(c, 0.0) - w) / (Complex::new(c, 0.0) + w);
    let rp = (n2 * c - w) / (n2 * c + w);
    0.5 * (rs.norm_sqr() + rp.norm_sqr())
}

/// How a block's core is found in an image (`block_signal`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockCoreConfig {
    /// Half-size of the square window around the centroid: it must hold the block's
    /// image and its skirt, its border ring only background.
    pub window_radius_px: u32,
    /// The core is the image eroded by this many pixels on every side (the PSF's and
    /// the pixel's reach: 3 px keeps the edge's share under ≈ 0.2 % for a Gaussian PSF of
    /// σ ≤ 1 px).
    pub edge_margin_px: u32,
    /// The image's extent: pixels above this fraction of the blob's height over its
    /// background (½: where a blurred edge crosses).
    pub level_fraction: f64,
}

impl Default for BlockCoreConfig {
    fn default() -> Self {
        BlockCoreConfig { window_radius_px: 12, edge_margin_px: 3, level_fraction: 0.5 }
    }
}

/// One block's image in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockSignal {
    /// Mean over the core of the value above the background (NaN with no core).
    pub signal: f64,
    /// The median of the window's border ring.
    pub background: f64,
    pub core_pixels: usize,
    /// Pixels of the image's extent (before the erosion).
    pub image_pixels: usize,
    /// The image's centroid (camera px), each pixel of its extent weighted by its value
    /// above the background (NaN with no image).
    pub centroid_px: [f64; 2],
}

/// The core signal of the block imaged around `centroid_px` (camera pixels) in `image`
/// (module doc): `None` where the window leaves the image.
pub fn block_signal(image: &MonoImage, centroid_px: [f64; 2], config: &BlockCoreConfig) -> Result<Option<BlockSignal>, CalibrateError> {
    image.check()?;
    if !(config.level_fraction > 0.0 && config.level_fraction < 1.0) {
        return Err(CalibrateError::invalid("level_fraction", format!("{} is not in (0, 1)", config.level_fraction)));
    }
    if config.window_radius_px <= config.edge_margin_px + 1 {
        return Err(CalibrateError::invalid("block core config", "window_radius_px must exceed edge_margin_px + 1"));
    }
    if !(centroid_px[0].is_finite() && centroid_px[1].is_finite()) {
        return Err(CalibrateError::invalid("centroid_px", "must be finite"));
    }
    let (w, h) = (image.width_px as i64, image.height_px as i64);
    let r = i64::from(config.window_radius_px);
    let (cx, cy) = ((centroid_px[0] - image.origin_px[0]).round() as i64, (centroid_px[1] - image.origin_px[1]).round() as i64);
    if cx - r < 0 || cy - r < 0 || cx + r >= w || cy + r >= h {
        return Ok(None);
    }
    let side = (2 * r + 1) as usize;
    let at = |i: usize, j: usize| f64::from(image.at((cx - r) as usize + i, (cy - r) as usize + j));
    let mut ring = Vec::with_capacity(4 * side);
    for j in 0..side {
        for i in 0..side {
            if i == 0 || j == 0 || i == side - 1 || j == side - 1 {
                ring.push(at(i, j));
            }
        }
    }
    ring.sort_by(f64::total_cmp);
    let background = ring[ring.len() / 2];
    // The blob's height: the largest 3 × 3 mean near the centre (less lifted by noise
    // than the largest pixel).
    let mut height = f64::NEG_INFINITY;
    for j in 1..side - 1 {
        for i in 1..side - 1 {
            let m = (0..9).map(|k| at(i + k % 3 - 1, j + k / 3 - 1)).sum::<f64>() / 9.0;
            height = height.max(m - background);
        }
    }
    if !(height > 0.0) {
        return Ok(Some(BlockSignal { signal: f64::NAN, background, core_pixels: 0, image_pixels: 0, centroid_px: [f64::NAN; 2] }));
    }
    let level = background + config.level_fraction * height;
    // The image: the 4-connected pixels above the level that hold the brightest pixel
    // within one pixel of the centroid.
    let c = r as usize;
    let seed = (0..9).map(|k| (c + k % 3 - 1, c + k / 3 - 1)).max_by(|a, b| at(a.0, a.1).total_cmp(&at(b.0, b.1))).expect("nine candidates");
    let mut inside = vec![false; side * side];
    if at(seed.0, seed.1) > level {
        let mut stack = vec![seed];
        inside[seed.1 * side + seed.0] = true;
        while let Some((i, j)) = stack.pop() {
            for (di, dj) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                let (ni, nj) = (i as i64 + di, j as i64 + dj);
                if ni < 0 || nj < 0 || ni >= side as i64 || nj >= side as i64 {
                    continue;
                }
                let (ni, nj) = (ni as usize, nj as usize);
                if !inside[nj * side + ni] && at(ni, nj) > level {
                    inside[nj * side + ni] = true;
                    stack.push((ni, nj));
                }
            }
        }
    }
    let image_pixels = inside.iter().filter(|v| **v).count();
    // The centroid over the image grown by 2 px, so its blurred edge counts whole.
    let near_image = |i: i64, j: i64| {
        (-2..=2).any(|dj| {
            (-2..=2).any(|di| {
                let (ni, nj) = (i + di, j + dj);
                ni >= 0 && nj >= 0 && ni < side as i64 && nj < side as i64 && inside[nj as usize * side + ni as usize]
            })
        })
    };
    let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for j in 0..side {
        for i in 0..side {
            if near_image(i as i64, j as i64) {
                let wgt = at(i, j) - background;
                (sw, sx, sy) = (sw + wgt, sx + wgt * i as f64, sy + wgt * j as f64);
            }
        }
    }
    let origin = [image.origin_px[0] + (cx - r) as f64, image.origin_px[1] + (cy - r) as f64];
    let centroid_px = if sw > 0.0 { [origin[0] + sx / sw, origin[1] + sy / sw] } else { [f64::NAN; 2] };
    let m = config.edge_margin_px as i64;
    let (mut sum, mut core) = (0.0, 0usize);
    for j in 0..side as i64 {
        for i in 0..side as i64 {
            let deep = (-m..=m).all(|dj| {
                (-m..=m).all(|di| {
                    let (ni, nj) = (i + di, j + dj);
                    ni >= 0 && nj >= 0 && ni < side as i64 && nj < side as i64 && inside[nj as usize * side + ni as usize]
                })
            });
            if deep {
                sum += at(i as usize, j as usize) - background;
                core += 1;
            }
        }
    }
    let signal = if core > 0 { sum / core as f64 } else { f64::NAN };
    Ok(Some(BlockSignal { signal, background, core_pixels: core, image_pixels, centroid_px }))
}

/// Where the camera sees the sphere mirror `point_world_m` (camera pixels; the lens
/// model applied): the sphere point whose normal bisects the directions to the camera
/// and to the point (Alhazen's problem, by fixed-point iteration: a contraction while
/// the radius is small against both distances). `None` if the point is inside the
/// sphere, the mirror point faces away from the camera, or it projects behind it. Used
/// to say where a block's image will fall before any frame is shown.
pub fn sphere_image_px(intrinsics: &CameraIntrinsics, centre_world_m: &Point3<f64>, radius_m: f64, point_world_m: &Point3<f64>) -> Option<[f64; 2]> {
    let camera_from_world = intrinsics.camera_from_world();
    let eye = camera_from_world.inverse() * Point3::origin();
    if !((eye - centre_world_m).norm() > radius_m && (point_world_m - centre_world_m).norm() > radius_m) {
        return None;
    }
    let mut n = ((eye - centre_world_m).normalize() + (point_world_m - centre_world_m).normalize()).try_normalize(1e-12)?;
    for _ in 0..100 {
        let x = centre_world_m + n * radius_m;
        let next = ((eye - x).normalize() + (point_world_m - x).normalize()).try_normalize(1e-12)?;
        let moved = (next - n).norm();
        n = next;
        if moved < 1e-13 {
            break;
        }
    }
    let x = centre_world_m + n * radius_m;
    if !(n.dot(&(eye - x)) > 0.0) {
        return None;
    }
    intrinsics.project(&(camera_from_world * x)).map(|p| [p.x, p.y])
}

/// One block as the flat-field fit takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatBlock {
    /// The block's centre in projector pixels.
    pub projector_px: [f64; 2],
    /// Its image's centroid in camera pixels.
    pub image_px: [f64; 2],
    /// Its core's mean signal above the background (any linear unit, the same for every
    /// block: one exposure, one drive).
    pub signal: f64,
    /// Pixels of its core (the fewest over the frames averaged).
    pub core_pixels: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenFlatConfig {
    pub min_core_pixels: usize,
    pub max_incidence_rad: f64,
    /// Total degree of the polynomial in `log G`.
    pub degree: usize,
    pub outlier_factor: f64,
    /// Relative residuals below this are never outliers.
    pub outlier_floor_rel: f64,
    /// The map's extent: the used blocks' centres' rectangle grown by this (e.g. half a
    /// block, whose pixels were measured).
    pub extent_margin_px: f64,
}

impl Default for ScreenFlatConfig {
    fn default() -> Self {
        ScreenFlatConfig { min_core_pixels: MIN_CORE_PIXELS, max_incidence_rad: super::DEFAULT_MAX_INCIDENCE_RAD, degree: 3, outlier_factor: 5.0, outlier_floor_rel: 0.02, extent_margin_px: 0.0 }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ScreenFlatInput {
    /// The camera's model; its `camera_from_world` places it in `W`.
    pub intrinsics: CameraIntrinsics,
    pub sphere_centre_world_m: Point3<f64>,
    pub sphere_radius_m: f64,
    pub material: SphereMaterial,
    pub blocks: Vec<FlatBlock>,
    pub projector_width_px: u32,
    pub projector_height_px: u32,
    pub config: ScreenFlatConfig,
}

/// What became of one block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlatBlockOutcome {
    Used,
    /// Its core holds fewer than `min_core_pixels`.
    TooSmall,
    /// Beyond the rim rule.
    Masked,
    /// Its centroid's ray misses the sphere.
    Missed,
    /// Off the fitted map by more than the outlier cut.
    Outlier,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatBlockFit {
    pub projector_px: [f64; 2],
    pub image_px: [f64; 2],
    pub core_pixels: usize,
    pub outcome: FlatBlockOutcome,
    /// Incidence on the sphere at the centroid (NaN if missed).
    pub incidence_rad: f64,
    /// `F(θ)` there (NaN if missed).
    pub fresnel: f64,
    /// `signal / F`: the screen's radiance toward the sphere, in the signal's unit.
    pub radiance: f64,
    /// `radiance / map − 1` before the map's normalisation (NaN unless used or an outlier).
    pub residual_rel: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ScreenFlatFit {
    /// `G` at the projector's resolution, mean 1 over `extent_px`.
    pub flat_field: FlatField,
    pub blocks: Vec<FlatBlockFit>,
    pub blocks_used: usize,
    pub blocks_too_small: usize,
    pub blocks_masked: usize,
    pub blocks_missed: usize,
    pub blocks_dropped: usize,
    /// RMS of the used blocks' `residual_rel`.
    pub residual_rms_rel: f64,
    /// The rectangle the map was fitted over: [x0, y0, x1, y1], inclusive.
    pub extent_px: [u32; 4],
    /// The map's least and largest value over `extent_px`.
    pub gain_range: [f64; 2],
    /// The least and largest `F` among the used blocks.
    pub fresnel_range: [f64; 2],
}

/// The monomials `u^a v^b`, `a + b ≤ degree`, in a fixed order.
fn basis(degree: usize, u: f64, v: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity((degree + 1) * (degree + 2) / 2);
    for total in 0..=degree {
        for b in 0..=total {
            out.push(u.powi((total - b) as i32) * v.powi(b as i32));
        }
    }
    out
}

/// Terms of a polynomial of total degree `degree` in two variables.
pub fn flat_terms(degree: usize) -> usize {
    (degree + 1) * (degree + 2) / 2
}

struct LogPoly {
    centre: [f64; 2],
    scale: [f64; 2],
    degree: usize,
    coefficients: DVector<f64>,
}

impl LogPoly {
    fn value(&self, p: [f64; 2]) -> f64 {
        let b = basis(self.degree, (p[0] - self.centre[0]) / self.scale[0], (p[1] - self.centre[1]) / self.scale[1]);
        b.iter().zip(self.coefficients.iter()).map(|(a, c)| a * c).sum::<f64>().exp()
    }
}

fn fit_log_poly(points: &[([f64; 2], f64)], degree: usize, centre: [f64; 2], scale: [f64; 2]) -> Result<LogPoly, CalibrateError> {
    let terms = flat_terms(degree);
    let mut a = DMatrix::<f64>::zeros(points.len(), terms);
    let mut y = DVector::<f64>::zeros(points.len());
    for (i, (p, g)) in points.iter().enumerate() {
        let b = basis(degree, (p[0] - centre[0]) / scale[0], (p[1] - centre[1]) / scale[1]);
        a.row_mut(i).copy_from_slice(&b);
        y[i] = g.ln();
    }
    let svd = a.svd(true, true);
    let s = &svd.singular_values;
    let (smax, smin) = (s.max(), s.min());
    if !(smin > 1e-9 * smax) {
        return Err(CalibrateError::DegenerateGeometry { reason: format!("the used blocks do not determine a degree-{degree} map (on a line, or too few in some part of the screen)") });
    }
    let coefficients = svd.solve(&y, 0.0).map_err(|e| CalibrateError::Unphysical { quantity: "screen flat field", reason: e.to_string() })?;
    Ok(LogPoly { centre, scale, degree, coefficients })
}

/// The screen's flat field from its blocks' cores seen in the sphere (module doc).
pub fn fit_screen_flat_field(input: &ScreenFlatInput) -> Result<ScreenFlatFit, CalibrateError> {
    let c = &input.config;
    input.material.validate()?;
    if !(input.sphere_radius_m.is_finite() && input.sphere_radius_m > 0.0) {
        return Err(CalibrateError::invalid("sphere_radius_m", format!("{} is not a positive length", input.sphere_radius_m)));
    }
    if !input.sphere_centre_world_m.coords.iter().all(|v| v.is_finite()) {
        return Err(CalibrateError::invalid("sphere_centre_world_m", "must be finite"));
    }
    if !(c.max_incidence_rad > 0.0 && c.max_incidence_rad <= std::f64::consts::FRAC_PI_2) {
        return Err(CalibrateError::invalid("max_incidence_rad", format!("{} is not in (0, π/2]", c.max_incidence_rad)));
    }
    if !(c.outlier_factor > 1.0) || !(c.outlier_floor_rel >= 0.0) || !(c.extent_margin_px >= 0.0) {
        return Err(CalibrateError::invalid("config", "outlier_factor must exceed 1, outlier_floor_rel and extent_margin_px be ≥ 0"));
    }
    if c.min_core_pixels == 0 {
        return Err(CalibrateError::invalid("min_core_pixels", "must be at least 1"));
    }
    let (pw, ph) = (input.projector_width_px, input.projector_height_px);
    if pw == 0 || ph == 0 {
        return Err(CalibrateError::invalid("projector size", "must be positive"));
    }
    let world_from_camera = input.intrinsics.camera_from_world().inverse();
    let eye = world_from_camera * Point3::origin();
    let mut blocks = Vec::with_capacity(input.blocks.len());
    for (i, b) in input.blocks.iter().enumerate() {
        if ![b.projector_px[0], b.projector_px[1], b.image_px[0], b.image_px[1]].iter().all(|v| v.is_finite()) {
            return Err(CalibrateError::invalid(format!("blocks[{i}]"), "positions must be finite"));
        }
        if !(b.projector_px[0] >= -0.5 && b.projector_px[1] >= -0.5 && b.projector_px[0] <= f64::from(pw) - 0.5 && b.projector_px[1] <= f64::from(ph) - 0.5) {
            return Err(CalibrateError::invalid(format!("blocks[{i}].projector_px"), format!("{:?} is outside the {pw} × {ph} projector", b.projector_px)));
        }
        let mut fit = FlatBlockFit {
            projector_px: b.projector_px,
            image_px: b.image_px,
            core_pixels: b.core_pixels,
            outcome: FlatBlockOutcome::TooSmall,
            incidence_rad: f64::NAN,
            fresnel: f64::NAN,
            radiance: f64::NAN,
            residual_rel: f64::NAN,
        };
        let d = world_from_camera * ray_camera(&input.intrinsics, b.image_px)?;
        match reflect::hit_sphere(&eye, &d, &input.sphere_centre_world_m, input.sphere_radius_m) {
            None => fit.outcome = FlatBlockOutcome::Missed,
            Some((_, n)) => {
                let cos_i = (-d.dot(&n)).clamp(0.0, 1.0);
                fit.incidence_rad = cos_i.acos();
                fit.fresnel = input.material.fresnel(cos_i);
                if b.core_pixels >= c.min_core_pixels {
                    if !(b.signal.is_finite() && b.signal > 0.0) {
                        return Err(CalibrateError::invalid(format!("blocks[{i}].signal"), format!("{} with a core of {} px: a lit block's signal is positive", b.signal, b.core_pixels)));
                    }
                    fit.radiance = b.signal / fit.fresnel;
                }
                fit.outcome = if fit.incidence_rad > c.max_incidence_rad {
                    FlatBlockOutcome::Masked
                } else if b.core_pixels < c.min_core_pixels {
                    FlatBlockOutcome::TooSmall
                } else {
                    FlatBlockOutcome::Used
                };
            }
        }
        blocks.push(fit);
    }
    let terms = flat_terms(c.degree);
    let used_points = |blocks: &[FlatBlockFit]| blocks.iter().filter(|b| b.outcome == FlatBlockOutcome::Used).map(|b| (b.projector_px, b.radiance)).collect::<Vec<_>>();
    let points = used_points(&blocks);
    if points.len() < 2 * terms {
        return Err(CalibrateError::TooFewSamples { input: format!("blocks with a core of ≥ {} px within the rim rule (a degree-{} map)", c.min_core_pixels, c.degree), found: points.len(), need: 2 * terms });
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for (p, _) in &points {
        (x0, y0, x1, y1) = (x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1]));
    }
    let centre = [0.5 * (x0 + x1), 0.5 * (y0 + y1)];
    let scale = [(0.5 * (x1 - x0)).max(1.0), (0.5 * (y1 - y0)).max(1.0)];
    let mut map = fit_log_poly(&points, c.degree, centre, scale)?;
    let residual = |map: &LogPoly, b: &FlatBlockFit| b.radiance / map.value(b.projector_px) - 1.0;
    let mut res: Vec<f64> = blocks.iter().filter(|b| b.outcome == FlatBlockOutcome::Used).map(|b| residual(&map, b).abs()).collect();
    res.sort_by(f64::total_cmp);
    let cut = (c.outlier_factor * res[res.len() / 2]).max(c.outlier_floor_rel);
    let mut dropped = 0;
    for b in blocks.iter_mut().filter(|b| b.outcome == FlatBlockOutcome::Used) {
        if residual(&map, b).abs() > cut {
            b.outcome = FlatBlockOutcome::Outlier;
            dropped += 1;
        }
    }
    if dropped > 0 {
        let points = used_points(&blocks);
        if points.len() < 2 * terms {
            return Err(CalibrateError::TooFewSamples { input: "blocks left after the outliers".into(), found: points.len(), need: 2 * terms });
        }
        map = fit_log_poly(&points, c.degree, centre, scale)?;
    }
    for b in blocks.iter_mut().filter(|b| matches!(b.outcome, FlatBlockOutcome::Used | FlatBlockOutcome::Outlier)) {
        b.residual_rel = residual(&map, b);
    }
    let used: Vec<&FlatBlockFit> = blocks.iter().filter(|b| b.outcome == FlatBlockOutcome::Used).collect();
    let residual_rms_rel = (used.iter().map(|b| b.residual_rel * b.residual_rel).sum::<f64>() / used.len() as f64).sqrt();
    let fresnel_range = used.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |r, b| [r[0].min(b.fresnel), r[1].max(b.fresnel)]);
    let m = c.extent_margin_px;
    let extent_px = [
        (x0 - m).ceil().clamp(0.0, f64::from(pw - 1)) as u32,
        (y0 - m).ceil().clamp(0.0, f64::from(ph - 1)) as u32,
        (x1 + m).floor().clamp(0.0, f64::from(pw - 1)) as u32,
        (y1 + m).floor().clamp(0.0, f64::from(ph - 1)) as u32,
    ];
    // Over the extent, then each pixel outside from the nearest pixel of the extent.
    let (ew, eh) = ((extent_px[2] - extent_px[0] + 1) as usize, (extent_px[3] - extent_px[1] + 1) as usize);
    let mut inner = vec![0.0f64; ew * eh];
    for j in 0..eh {
        for i in 0..ew {
            inner[j * ew + i] = map.value([f64::from(extent_px[0]) + i as f64, f64::from(extent_px[1]) + j as f64]);
        }
    }
    let mean = inner.iter().sum::<f64>() / inner.len() as f64;
    if !(mean.is_finite() && mean > 0.0) {
        return Err(CalibrateError::Unphysical { quantity: "screen flat field", reason: format!("the fitted map's mean over the blocks' extent is {mean}") });
    }
    inner.iter_mut().for_each(|g| *g /= mean);
    let gain_range = inner.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |r, g| [r[0].min(*g), r[1].max(*g)]);
    let mut gain = vec![0.0f32; pw as usize * ph as usize];
    for y in 0..ph {
        let j = (y.clamp(extent_px[1], extent_px[3]) - extent_px[1]) as usize;
        for x in 0..pw {
            let i = (x.clamp(extent_px[0], extent_px[2]) - extent_px[0]) as usize;
            gain[y as usize * pw as usize + x as usize] = inner[j * ew + i] as f32;
        }
    }
    let count = |o: FlatBlockOutcome| blocks.iter().filter(|b| b.outcome == o).count();
    Ok(ScreenFlatFit {
        flat_field: FlatField::new(pw, ph, gain),
        blocks_used: count(FlatBlockOutcome::Used),
        blocks_too_small: count(FlatBlockOutcome::TooSmall),
        blocks_masked: count(FlatBlockOutcome::Masked),
        blocks_missed: count(FlatBlockOutcome::Missed),
        blocks_dropped: dropped,
        blocks,
        residual_rms_rel,
        extent_px,
        gain_range,
        fresnel_range,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use vilcap_twin::geometry::Camera;

    const RADIUS_M: f64 = 0.04;
    const EYE_M: [f64; 3] = [0.35, 0.92, -0.25];
    const DISC_PX: f64 = 330.0;

    /// A 1600 × 1600 camera at `EYE_M` seeing the sphere (at the origin) as a disc of
    /// `DISC_PX` radius.
    fn camera() -> Camera {
        let d = Vector3::from(EYE_M).norm();
        let f = DISC_PX / (RADIUS_M / d).asin().tan();
        Camera::look_at(1600, 1600, 2.0 * (800.0 / f).atan(), EYE_M, [0.0; 3], [0.0, 0.0, 1.0]).unwrap()
    }

    /// Incidence cosine of the camera ray through `u` on the sphere (None: a miss).
    fn cos_incidence(cam: &Camera, u: [f64; 2]) -> Option<f64> {
        let ray = cam.ray_through_pixel(u[0], u[1]).unwrap();
        let (o, d) = (Point3::from(ray.origin_m), Vector3::from(ray.dir).normalize());
        let (x, n) = reflect::hit_sphere(&o, &d, &Point3::origin(), RADIUS_M)?;
        let _ = x;
        Some(-d.dot(&n))
    }

    /// A smooth `G` that a cubic in `log` holds exactly, over a 1024 × 768 projector.
    fn log_cubic(p: [f64; 2]) -> f64 {
        let (u, v) = ((p[0] - 512.0) / 400.0, (p[1] - 384.0) / 300.0);
        (0.1 * u - 0.25 * v + 0.05 * u * u - 0.03 * u * v + 0.04 * v * v + 0.02 * u * u * v - 0.01 * v * v * v).exp()
    }

    /// An `n` × `n` grid of blocks: image points ± `span` of the disc's radius about its
    /// centre, projector pixels on a grid (the fit reads only the incidence from the
    /// image), signal `scale · G(p) · F(θ)`.
    fn blocks(cam: &Camera, n: usize, span: f64, g: &dyn Fn([f64; 2]) -> f64, noise: &dyn Fn(usize) -> f64) -> Vec<FlatBlock> {
        let c = cam.project([0.0; 3]).unwrap();
        let mut out = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let t = |k: usize| 2.0 * k as f64 / (n - 1) as f64 - 1.0;
                let u = [c[0] + span * DISC_PX * t(i), c[1] + span * DISC_PX * t(j)];
                let p = [100.0 + 824.0 * i as f64 / (n - 1) as f64, 80.0 + 608.0 * j as f64 / (n - 1) as f64];
                let f = SphereMaterial::CHROME_GREEN.fresnel(cos_incidence(cam, u).unwrap());
                out.push(FlatBlock { projector_px: p, image_px: u, signal: 2000.0 * g(p) * f * (1.0 + noise(out.len())), core_pixels: 25 });
            }
        }
        out
    }

    fn input(cam: &Camera, blocks: Vec<FlatBlock>) -> ScreenFlatInput {
        ScreenFlatInput {
            intrinsics: cam.intrinsics(),
            sphere_centre_world_m: Point3::origin(),
            sphere_radius_m: RADIUS_M,
            material: SphereMaterial::CHROME_GREEN,
            blocks,
            projector_width_px: 1024,
            projector_height_px: 768,
            config: ScreenFlatConfig::default(),
        }
    }

    /// The map against `g`, both at mean 1 over the fit's extent: the largest relative
    /// difference.
    fn max_rel_error(fit: &ScreenFlatFit, g: &dyn Fn([f64; 2]) -> f64) -> f64 {
        let [x0, y0, x1, y1] = fit.extent_px;
        let pixels: Vec<[u32; 2]> = (y0..=y1).step_by(7).flat_map(|y| (x0..=x1).step_by(7).map(move |x| [x, y])).collect();
        let mean_g = pixels.iter().map(|p| g(p.map(f64::from))).sum::<f64>() / pixels.len() as f64;
        let mean_e = pixels.iter().map(|p| f64::from(fit.flat_field.gain_at(p[0], p[1]).unwrap())).sum::<f64>() / pixels.len() as f64;
        pixels.iter().map(|p| ((f64::from(fit.flat_field.gain_at(p[0], p[1]).unwrap()) / mean_e) / (g(p.map(f64::from)) / mean_g) - 1.0).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn fresnel_at_normal_incidence_and_near_grazing() {
        for m in [SphereMaterial::CHROME_GREEN, SphereMaterial { eta: 0.2, kappa: 3.6 }, SphereMaterial { eta: 1.5, kappa: 0.0 }] {
            let normal = ((m.eta - 1.0).powi(2) + m.kappa * m.kappa) / ((m.eta + 1.0).powi(2) + m.kappa * m.kappa);
            assert!((m.fresnel(1.0) - normal).abs() < 1e-12, "{m:?}: {} vs {normal}", m.fresnel(1.0));
            assert!(m.fresnel(0.0) == 1.0 || (m.fresnel(0.0) - 1.0).abs() < 1e-12, "{m:?}");
            // 89.9°: within 1 % of total reflection, and rising toward it.
            let near = m.fresnel(0.1f64.to_radians().sin());
            assert!(near > 0.98 && near < 1.0, "{m:?}: {near}");
            assert!(m.fresnel(1.0f64.to_radians().sin()) < near);
        }
        // Glass: 4 % at normal incidence, only s light at Brewster's angle.
        let glass = SphereMaterial { eta: 1.5, kappa: 0.0 };
        assert!((glass.fresnel(1.0) - 0.04).abs() < 1e-12);
        let brewster = 1.5f64.atan();
        let (ci, ct) = (brewster.cos(), (brewster.sin() / 1.5).asin().cos());
        let rs = (ci - 1.5 * ct) / (ci + 1.5 * ct);
        assert!((glass.fresnel(ci) - 0.5 * rs * rs).abs() < 1e-12);
        // Chrome's dip below its normal value before the rise (a metal's p minimum).
        let chrome = SphereMaterial::CHROME_GREEN;
        assert!(chrome.fresnel(60f64.to_radians().cos()) < chrome.fresnel(1.0));
        // The twin's closed form (PBRT's) agrees at every angle.
        for k in 0..=90 {
            let c = (f64::from(k)).to_radians().cos();
            let twin = vilcap_twin::rig::conductor_fresnel(c, chrome.eta, chrome.kappa);
            assert!((chrome.fresnel(c) - twin).abs() < 1e-12, "{k}°: {} vs {twin}", chrome.fresnel(c));
        }
    }

    #[test]
    fn synthetic_blocks_recover_a_known_flat_field() {
        let cam = camera();
        // Exact: G a cubic in log, F from each block's incidence.
        let fit = fit_screen_flat_field(&input(&cam, blocks(&cam, 9, 0.6, &log_cubic, &|_| 0.0))).unwrap();
        assert_eq!((fit.blocks_used, fit.blocks_too_small, fit.blocks_masked, fit.blocks_dropped), (81, 0, 0, 0));
        assert!(max_rel_error(&fit, &log_cubic) < 1e-6, "{}", max_rel_error(&fit, &log_cubic));
        assert!(fit.residual_rms_rel < 1e-9);
        assert_eq!(fit.extent_px, [100, 80, 924, 688]);
        assert!((fit.flat_field.map.width_px, fit.flat_field.map.height_px) == (1024, 768));
        fit.flat_field.validate().unwrap();
        // Outside the extent: the nearest extent pixel's value.
        assert_eq!(fit.flat_field.gain_at(0, 0), fit.flat_field.gain_at(100, 80));
        assert_eq!(fit.flat_field.gain_at(1023, 400), fit.flat_field.gain_at(924, 400));
        // The correction matters: chrome's F over 0–35° of incidence.
        assert!(fit.fresnel_range[1] - fit.fresnel_range[0] > 1e-4);
        // A keystone-like rational G (no cubic holds it) and 1 % noise per block.
        let keystone = |p: [f64; 2]| (1.0 + 0.25 * (p[1] - 384.0) / 384.0 - 0.1 * (p[0] - 512.0) / 512.0).powi(-3);
        let noise = |i: usize| 0.01 * (2.0 * ((i * 7919 % 101) as f64 / 100.0) - 1.0);
        let fit = fit_screen_flat_field(&input(&cam, blocks(&cam, 9, 0.6, &keystone, &noise))).unwrap();
        let err = max_rel_error(&fit, &keystone);
        assert!(err < 0.01 && fit.residual_rms_rel < 0.01, "{err} {}", fit.residual_rms_rel);
        // Without the correction the same blocks are off by F's spread.
        let mut flat = input(&cam, blocks(&cam, 9, 0.6, &log_cubic, &|_| 0.0));
        flat.material = SphereMaterial { eta: 1.0, kappa: 1e-9 };
        let uncorrected = fit_screen_flat_field(&flat).unwrap();
        assert!(max_rel_error(&uncorrected, &log_cubic) > 1e-4);
    }

    #[test]
    fn small_blobs_rim_and_misses_are_left_out_and_counted() {
        let cam = camera();
        let c = cam.project([0.0; 3]).unwrap();
        let mut all = blocks(&cam, 9, 0.6, &log_cubic, &|_| 0.0);
        let exact = fit_screen_flat_field(&input(&cam, all.clone())).unwrap();
        // A block whose core is 8 px, one beyond the rim rule, one off the disc; each
        // with a wrong signal that would spoil the map if it were used.
        all[10].core_pixels = 8;
        all[10].signal *= 3.0;
        let rim = (0..1000).map(|k| [c[0] + DISC_PX * (0.95 + 0.00005 * k as f64), c[1]]).find(|u| cos_incidence(&cam, *u).is_some_and(|ci| ci < 75f64.to_radians().cos())).unwrap();
        all.push(FlatBlock { projector_px: [500.0, 400.0], image_px: rim, signal: 1.0, core_pixels: 25 });
        all.push(FlatBlock { projector_px: [500.0, 420.0], image_px: [c[0] + 1.2 * DISC_PX, c[1]], signal: 1.0, core_pixels: 25 });
        let fit = fit_screen_flat_field(&input(&cam, all)).unwrap();
        assert_eq!((fit.blocks_used, fit.blocks_too_small, fit.blocks_masked, fit.blocks_missed, fit.blocks_dropped), (80, 1, 1, 1, 0));
        assert_eq!(fit.blocks[10].outcome, FlatBlockOutcome::TooSmall);
        assert!(fit.blocks[81].incidence_rad > 75f64.to_radians() && fit.blocks[82].incidence_rad.is_nan());
        assert!(max_rel_error(&fit, &log_cubic) < 1e-6);
        assert!(max_rel_error(&exact, &log_cubic) < 1e-6);
        // An outlier among the used (a block that saw something else) is dropped.
        let mut odd = blocks(&cam, 9, 0.6, &log_cubic, &|_| 0.0);
        odd[40].signal *= 1.2;
        let fit = fit_screen_flat_field(&input(&cam, odd)).unwrap();
        assert_eq!((fit.blocks_used, fit.blocks_dropped), (80, 1));
        assert_eq!(fit.blocks[40].outcome, FlatBlockOutcome::Outlier);
        // Too few blocks for a cubic; a bad material; a non-positive signal.
        let few: Vec<FlatBlock> = blocks(&cam, 4, 0.6, &log_cubic, &|_| 0.0);
        assert!(matches!(fit_screen_flat_field(&input(&cam, few)), Err(CalibrateError::TooFewSamples { found: 16, need: 20, .. })));
        let mut bad = input(&cam, blocks(&cam, 9, 0.6, &log_cubic, &|_| 0.0));
        bad.material.eta = -1.0;
        assert!(fit_screen_flat_field(&bad).is_err());
        let mut dark = blocks(&cam, 9, 0.6, &log_cubic, &|_| 0.0);
        dark[3].signal = 0.0;
        assert!(fit_screen_flat_field(&input(&cam, dark)).unwrap_err().to_string().contains("blocks[3].signal"));
    }

    /// A uniform `side` × `side` px square of `value` on a background, blurred by a
    /// Gaussian of σ 1 px (sampled at 4 × 4 points per pixel).
    fn square_image(side: f64, value: f64, background: f64) -> MonoImage {
        let (w, h) = (41u32, 41u32);
        let (cx, cy) = (20.3, 19.8);
        let inside = |x: f64, y: f64| ((x - cx).abs() <= 0.5 * side && (y - cy).abs() <= 0.5 * side) as u8 as f64;
        let sharp: Vec<f64> = (0..w * h)
            .map(|i| {
                let (x, y) = (f64::from(i % w), f64::from(i / w));
                (0..16).map(|k| inside(x - 0.375 + 0.25 * f64::from(k % 4), y - 0.375 + 0.25 * f64::from(k / 4))).sum::<f64>() / 16.0
            })
            .collect();
        let g: Vec<f64> = (-4..=4).map(|i: i32| (-f64::from(i * i) / 2.0).exp()).collect();
        let gs: f64 = g.iter().sum();
        let at = |v: &[f64], x: i64, y: i64| if x >= 0 && y >= 0 && x < w as i64 && y < h as i64 { v[(y * w as i64 + x) as usize] } else { 0.0 };
        let pass = |v: &[f64], dx: i64, dy: i64| (0..w * h).map(|i| (-4..=4).map(|t: i64| g[(t + 4) as usize] * at(v, i64::from(i % w) + t * dx, i64::from(i / w) + t * dy)).sum::<f64>() / gs).collect::<Vec<f64>>();
        let blurred = pass(&pass(&sharp, 1, 0), 0, 1);
        MonoImage::new(w, h, [100.0, 200.0], blurred.iter().map(|b| (background + value * b) as f32).collect()).unwrap()
    }

    #[test]
    fn a_block_core_reads_the_plateau_and_a_small_blob_has_none() {
        let config = BlockCoreConfig::default();
        let big = square_image(13.0, 2000.0, 40.0);
        let b = block_signal(&big, [120.3, 219.8], &config).unwrap().unwrap();
        assert!(b.core_pixels >= 25 && (b.signal / 2000.0 - 1.0).abs() < 0.002, "{b:?}");
        assert!((b.background - 40.0).abs() < 1e-3 && b.image_pixels >= 144, "{b:?}");
        // (The square is sampled at quarter pixels: its edges move by up to 1/8 px.)
        assert!((b.centroid_px[0] - 120.3).abs() < 0.1 && (b.centroid_px[1] - 219.8).abs() < 0.1, "{b:?}");
        // A 3 × 3 px image with a 1 px PSF: no pixel sees only the block.
        let small = square_image(3.0, 2000.0, 40.0);
        let s = block_signal(&small, [120.3, 219.8], &config).unwrap().unwrap();
        assert!(s.core_pixels < MIN_CORE_PIXELS, "{s:?}");
        // A window off the image, a bad config.
        assert_eq!(block_signal(&big, [102.0, 219.8], &config).unwrap(), None);
        assert!(block_signal(&big, [120.0, 220.0], &BlockCoreConfig { level_fraction: 1.5, ..config }).is_err());
    }

    #[test]
    fn the_image_of_a_mirrored_point_is_where_its_ray_left() {
        let cam = camera();
        let k = cam.intrinsics();
        let c = cam.project([0.0; 3]).unwrap();
        let eye = Point3::from(cam.centre_m());
        for (du, dv) in [(0.0, 0.0), (150.0, -80.0), (-200.0, 120.0), (30.0, 290.0)] {
            let u = [c[0] + du, c[1] + dv];
            let ray = cam.ray_through_pixel(u[0], u[1]).unwrap();
            let d = Vector3::from(ray.dir).normalize();
            let (x, n) = reflect::hit_sphere(&eye, &d, &Point3::origin(), RADIUS_M).unwrap();
            let target = x + reflect::reflect(&d, &n) * 1.1;
            let back = sphere_image_px(&k, &Point3::origin(), RADIUS_M, &target).unwrap();
            assert!((back[0] - u[0]).hypot(back[1] - u[1]) < 1e-6, "{u:?} → {back:?}");
        }
        assert_eq!(sphere_image_px(&k, &Point3::origin(), RADIUS_M, &Point3::new(0.0, 0.0, 0.01)), None);
    }
}
