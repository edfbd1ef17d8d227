//! From an HDR image to a [`VertexView`]: which vertices the camera sees, and the
//! radiance each sends toward it.
//!
//! The inputs are plain types, so the core needs neither the scene nor the twin:
//!
//! - a pinhole camera ([`PinholeCamera`]): intrinsics `fx, fy, cx, cy` in pixels with
//!   pixel `(i, j)`'s centre at `(i, j)` (integer coordinates), the image size, and the
//!   rigid transform from the object's (board) frame to the camera's (x right, y down,
//!   z forward: `u = fx x/z + cx`, `v = fy y/z + cy`). Lens distortion is removed
//!   upstream: the image is the undistorted one.
//! - the image ([`HdrImage`]): linear RGB `f32`, row-major, with a per-pixel validity
//!   mask (false where the pose's result is saturated, invalid or masked by the rig)
//!   and optionally its per-pixel variance.
//! - the mesh ([`SurfaceGeometry`]).
//!
//! A vertex is *seen* when, in this order of reasons (each vertex counts under the
//! first that applies, [`SamplingStats`]):
//!
//! 1. it lies in front of the camera and its projection is inside the image with the
//!    margin bilinear sampling needs (its four taps are pixels), plus `margin_px`;
//! 2. it faces the camera: `n · (eye − p)/‖eye − p‖ > min_cos_view`;
//! 3. it is not occluded: the mesh's triangles are rasterised into a depth buffer at
//!    image resolution (nearest surface per pixel centre, depth interpolated exactly
//!    as `1/z` in the image), and at each of the four taps the buffer's depth is the
//!    vertex's own to within `z · (depth_tolerance_rel + 1.5 tanθ / f)` — the second
//!    term is how far the vertex's own surface, at view angle θ, moves in depth across
//!    the taps. A tap showing a surface in front (an occluder) or behind (the vertex
//!    sits on a silhouette, its bilinear sample would mix another surface) fails.
//! 4. all four taps are valid pixels with finite values.
//!
//! Its radiance is then the bilinear blend of the four taps (and its variance, where
//! the image has one, `Σ wₖ² varₖ`: the taps' noise is independent).
//!
//! Triangles with a corner at or behind the camera's plane are not rasterised (no near
//! clipping: in a capture the object is wholly in front of every camera).

mod raster;

#[cfg(test)]
mod tests;

use crate::surface::{SlfError, SurfaceGeometry, VertexView};

/// Pinhole intrinsics in pixels, pixel centres at integer coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub width: usize,
    pub height: usize,
}

/// `x_to = rotation · x_from + translation_m`; `rotation` row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidTransform {
    pub rotation: [[f64; 3]; 3],
    pub translation_m: [f64; 3],
}

impl RigidTransform {
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let t = &self.translation_m;
        [0, 1, 2].map(|i| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + t[i])
    }

    /// The origin of the target frame (the camera's centre) in the source frame:
    /// `−Rᵀ t`.
    pub fn origin_in_source(&self) -> [f64; 3] {
        let r = &self.rotation;
        let t = &self.translation_m;
        [0, 1, 2].map(|j| -(r[0][j] * t[0] + r[1][j] * t[1] + r[2][j] * t[2]))
    }

    /// A camera at `eye_m` looking at `target_m`, with `up` (in the source frame) up in
    /// the image (camera frame x right, y down, z forward); `None` when the viewing
    /// direction is zero or parallel to `up`.
    pub fn look_at(eye_m: [f64; 3], target_m: [f64; 3], up: [f64; 3]) -> Option<RigidTransform> {
        let z = unit(sub(target_m, eye_m))?;
        let x = unit(cross(z, up))?;
        let y = cross(z, x);
        let rotation = [x, y, z];
        let translation_m = [0, 1, 2].map(|i| -dot(rotation[i], eye_m));
        Some(RigidTransform { rotation, translation_m })
    }

    fn check(&self) -> Result<(), SlfError> {
        if !(self.rotation.iter().flatten().chain(&self.translation_m).all(|v| v.is_finite())) {
            return Err(SlfError::Transform(format!("{self:?} is not finite")));
        }
        let r = &self.rotation;
        let mut worst = 0f64;
        for i in 0..3 {
            for j in 0..3 {
                let g = dot(r[i], r[j]) - if i == j { 1.0 } else { 0.0 };
                worst = worst.max(g.abs());
            }
        }
        let det = dot(r[0], cross(r[1], r[2]));
        if worst > 1e-6 || det < 0.0 {
            return Err(SlfError::Transform(format!("the rotation is not a rotation (‖RRᵀ − I‖∞ = {worst:.3e}, det = {det:.6})")));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    pub intrinsics: Intrinsics,
    pub camera_from_object: RigidTransform,
}

impl PinholeCamera {
    /// The camera's centre in the object's frame.
    pub fn eye_m(&self) -> [f64; 3] {
        self.camera_from_object.origin_in_source()
    }

    fn check(&self) -> Result<(), SlfError> {
        let k = &self.intrinsics;
        if ![k.fx, k.fy, k.cx, k.cy].iter().all(|v| v.is_finite()) || k.fx <= 0.0 || k.fy <= 0.0 {
            return Err(SlfError::Intrinsics(format!("fx {}, fy {} must be finite and positive, cx {}, cy {} finite", k.fx, k.fy, k.cx, k.cy)));
        }
        if k.width < 2 || k.height < 2 {
            return Err(SlfError::Intrinsics(format!("an image of {} × {} px has no bilinear neighbourhood", k.width, k.height)));
        }
        self.camera_from_object.check()
    }
}

/// One HDR image: linear RGB, row-major (`rgb[y * width + x]`).
#[derive(Debug, Clone, Copy)]
pub struct HdrImage<'a> {
    pub width: usize,
    pub height: usize,
    pub rgb: &'a [[f32; 3]],
    /// False where the pixel is saturated, invalid, or masked by the rig.
    pub valid: &'a [bool],
    /// Per-pixel variance of the radiance (one value for the three channels), if known.
    pub variance: Option<&'a [f32]>,
}

impl HdrImage<'_> {
    fn check(&self, k: &Intrinsics) -> Result<(), SlfError> {
        if (self.width, self.height) != (k.width, k.height) {
            return Err(SlfError::ImageSize { camera: (k.width, k.height), image: (self.width, self.height) });
        }
        let pixels = self.width * self.height;
        let lengths = [("rgb", self.rgb.len()), ("valid", self.valid.len())].into_iter().chain(self.variance.map(|v| ("variance", v.len())));
        for (field, found) in lengths {
            if found != pixels {
                return Err(SlfError::ImageLength { field, expected: pixels, found });
            }
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplingConfig {
    /// Depth agreement at the taps, relative to the vertex's depth (besides the slope
    /// term, see the module's text).
    pub depth_tolerance_rel: f64,
    /// The least cosine between the normal and the direction to the camera.
    pub min_cos_view: f64,
    /// Extra pixels kept clear of the image's border beyond the bilinear taps.
    pub margin_px: f64,
}

impl Default for SamplingConfig {
    fn default() -> Self {
        SamplingConfig { depth_tolerance_rel: 0.005, min_cos_view: 0.1, margin_px: 0.0 }
    }
}

impl SamplingConfig {
    fn check(&self) -> Result<(), SlfError> {
        let ok = self.depth_tolerance_rel.is_finite() && self.depth_tolerance_rel >= 0.0 && self.min_cos_view.is_finite() && self.min_cos_view < 1.0 && self.margin_px.is_finite() && self.margin_px >= 0.0;
        if !ok {
            return Err(SlfError::Config(format!("sampling configuration {self:?}: tolerances must be finite and non-negative, min_cos_view below 1")));
        }
        Ok(())
    }
}

/// Why vertices were not seen in one image (each counted once, under its first
/// reason), for the journal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SamplingStats {
    pub vertices: usize,
    pub seen: usize,
    /// Behind the camera, or projected outside the image (with the bilinear margin).
    pub outside: usize,
    pub back_facing: usize,
    /// Another surface at a tap (in front, or behind at a silhouette).
    pub occluded: usize,
    /// A tap is an invalid pixel (saturated, invalid, masked) or not finite.
    pub invalid_pixels: usize,
}

/// Turns images into vertex samples, keeping its buffers between images (the depth
/// buffer, the projected vertices, the samples).
#[derive(Debug, Clone, Default)]
pub struct Sampler {
    config: SamplingConfig,
    /// `1/z` of the nearest surface per pixel (0 where none).
    inv_depth: Vec<f32>,
    projected: Vec<raster::Projected>,
    radiance: Vec<[f64; 3]>,
    seen: Vec<bool>,
    variance: Vec<f64>,
    eye_m: [f64; 3],
    /// The last image's width.
    width: usize,
    stats: SamplingStats,
}

impl Sampler {
    pub fn new(config: SamplingConfig) -> Result<Sampler, SlfError> {
        config.check()?;
        Ok(Sampler { config, ..Default::default() })
    }

    /// Sample one image at every vertex. The results stay in the sampler until the next
    /// call ([`Sampler::view`], [`Sampler::variance`]).
    pub fn sample(&mut self, geometry: &SurfaceGeometry, camera: &PinholeCamera, image: &HdrImage) -> Result<SamplingStats, SlfError> {
        camera.check()?;
        image.check(&camera.intrinsics)?;
        let k = camera.intrinsics;
        self.eye_m = camera.eye_m();
        self.width = k.width;
        raster::project(geometry, camera, &mut self.projected);
        raster::depth_buffer(&self.projected, &geometry.triangles, k.width, k.height, &mut self.inv_depth);
        let n = geometry.vertex_count();
        self.radiance.clear();
        self.radiance.resize(n, [0.0; 3]);
        self.seen.clear();
        self.seen.resize(n, false);
        self.variance.clear();
        self.variance.resize(n, f64::INFINITY);
        let ctx = Context { geometry, image, inv_depth: &self.inv_depth, config: self.config, intrinsics: k, eye_m: self.eye_m };
        let threads = std::thread::available_parallelism().map_or(1, |t| t.get()).min(n / MIN_VERTICES_PER_THREAD).max(1);
        let mut stats = SamplingStats { vertices: n, ..Default::default() };
        if threads == 1 {
            stats.add(ctx.range(0, &self.projected, &mut self.radiance, &mut self.seen, &mut self.variance));
        } else {
            // The taps' loads miss the caches (vertices are not in image order): spread
            // over the cores.
            let chunk = n.div_ceil(threads);
            let ctx = &ctx;
            let parts: Vec<SamplingStats> = std::thread::scope(|s| {
                let handles: Vec<_> = self
                    .projected
                    .chunks(chunk)
                    .zip(self.radiance.chunks_mut(chunk))
                    .zip(self.seen.chunks_mut(chunk))
                    .zip(self.variance.chunks_mut(chunk))
                    .enumerate()
                    .map(|(c, (((p, r), sn), var))| s.spawn(move || ctx.range(c * chunk, p, r, sn, var)))
                    .collect();
                handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
            });
            parts.into_iter().for_each(|p| stats.add(p));
        }
        self.stats = stats;
        Ok(stats)
    }

    /// The last sampled image as the core takes it in, under the caller's image id.
    pub fn view(&self, image: usize) -> VertexView<'_> {
        VertexView { image, eye_m: self.eye_m, radiance: &self.radiance, seen: &self.seen }
    }

    /// The last image's per-vertex variance (infinite where not seen or the image had
    /// none).
    pub fn variance(&self) -> &[f64] {
        &self.variance
    }

    pub fn stats(&self) -> SamplingStats {
        self.stats
    }

    /// The last depth buffer's depth at pixel `(x, y)` (infinite where no surface or
    /// outside the image).
    pub fn depth_at(&self, x: usize, y: usize) -> f64 {
        if x >= self.width {
            return f64::INFINITY;
        }
        let id = self.inv_depth.get(y * self.width + x).copied().unwrap_or(0.0);
        if id > 0.0 {
            1.0 / id as f64
        } else {
            f64::INFINITY
        }
    }
}

/// Below this many vertices a thread costs more than it saves.
const MIN_VERTICES_PER_THREAD: usize = 4096;

/// What every vertex's test reads.
struct Context<'a> {
    geometry: &'a SurfaceGeometry,
    image: &'a HdrImage<'a>,
    inv_depth: &'a [f32],
    config: SamplingConfig,
    intrinsics: Intrinsics,
    eye_m: [f64; 3],
}

impl Context<'_> {
    /// Vertices `first ..` (as many as `projected` holds): the tests, and the samples
    /// of those seen, into the slices (indexed from `first`).
    fn range(&self, first: usize, projected: &[raster::Projected], radiance: &mut [[f64; 3]], seen: &mut [bool], variance: &mut [f64]) -> SamplingStats {
        let mut stats = SamplingStats::default();
        let (config, k, geometry, image) = (self.config, self.intrinsics, self.geometry, self.image);
        let f_min = k.fx.min(k.fy);
        let (w, h) = (k.width, k.height);
        let lo = config.margin_px;
        let (hi_u, hi_v) = ((w - 1) as f64 - config.margin_px, (h - 1) as f64 - config.margin_px);
        for (i, p) in projected.iter().enumerate() {
            let v = first + i;
            let (u, vv, z) = (p.u, p.v, p.z);
            // `!(… )` also catches NaN.
            if !(p.z > 0.0 && u >= lo && vv >= lo && u < hi_u && vv < hi_v) {
                stats.outside += 1;
                continue;
            }
            let pos = geometry.positions_m[v];
            let d = sub(self.eye_m, pos);
            let dist = dot(d, d).sqrt();
            let cos = dot(geometry.frames[v].normal, d) / dist;
            if !(cos > config.min_cos_view) {
                stats.back_facing += 1;
                continue;
            }
            // u, v ≥ 0 here: truncation is the floor.
            let (i0, j0) = (u as usize, vv as usize);
            let (au, av) = (u - i0 as f64, vv - j0 as f64);
            let taps = [j0 * w + i0, j0 * w + i0 + 1, (j0 + 1) * w + i0, (j0 + 1) * w + i0 + 1];
            let weights = [(1.0 - au) * (1.0 - av), au * (1.0 - av), (1.0 - au) * av, au * av];
            let tan = (1.0 - cos * cos).max(0.0).sqrt() / cos;
            let tol = z * (config.depth_tolerance_rel + 1.5 * tan / f_min);
            let (near, far) = (1.0 / (z + tol), if z > tol { 1.0 / (z - tol) } else { f64::INFINITY });
            if !taps.iter().all(|t| {
                let id = self.inv_depth[*t] as f64;
                id >= near && id <= far
            }) {
                stats.occluded += 1;
                continue;
            }
            let mut rgb = [0.0; 3];
            let mut ok = true;
            for (t, wt) in taps.iter().zip(weights) {
                ok &= image.valid[*t];
                let px = image.rgb[*t];
                for c in 0..3 {
                    rgb[c] += wt * px[c] as f64;
                }
            }
            if !(ok && rgb.iter().all(|c| c.is_finite())) {
                stats.invalid_pixels += 1;
                continue;
            }
            if let Some(var) = image.variance {
                variance[i] = taps.iter().zip(weights).map(|(t, wt)| wt * wt * var[*t] as f64).sum();
            }
            radiance[i] = rgb;
            seen[i] = true;
            stats.seen += 1;
        }
        stats
    }
}

impl SamplingStats {
    fn add(&mut self, o: SamplingStats) {
        self.seen += o.seen;
        self.outside += o.outside;
        self.back_facing += o.back_facing;
        self.occluded += o.occluded;
        self.invalid_pixels += o.invalid_pixels;
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n.is_finite() && n > 1e-12).then(|| a.map(|x| x / n))
}
