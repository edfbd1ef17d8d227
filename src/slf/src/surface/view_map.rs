//! A view map: `k` values per view direction, resampled from the scattered directions
//! the images happened to be taken from onto a regular grid over the disk
//! (`crate::wls::disk_from_direction`'s equal-area map), then read bilinearly.
//!
//! Each texel is a moving least-squares fit: a linear function of the disk position
//! fitted to the samples within a Wendland support around the texel, its value at the
//! texel kept. The support grows until enough samples surround the texel for the
//! linear fit to be determined (else the weighted mean), so dense and sparse regions
//! both get a value, and a linear trend is reproduced exactly — which a weighted mean
//! (Shepard) would flatten between views.

use nalgebra::{Matrix3, Vector3};

use crate::wls::{disk_from_direction, wendland_c2};

#[derive(Debug, Clone)]
pub struct ViewMap {
    size: usize,
    values: usize,
    /// size × size texels, `values` each.
    texels: Vec<f64>,
}

/// Samples with positive weight a texel's linear fit asks for.
const MIN_SAMPLES: usize = 6;
/// The first support, in mean sample spacings.
const FIRST_SUPPORT_SPACINGS: f64 = 1.8;
const SUPPORT_GROWTH: f64 = 1.4;
/// The fit's normal matrix must be at least this well conditioned (smallest over
/// largest eigenvalue) for its slope terms to be used.
const MIN_CONDITION: f64 = 1e-3;
/// The slope is used only where the samples' weighted centroid lies within this
/// fraction of the support from the texel.
const MAX_CENTROID_OFFSET: f64 = 0.35;

impl ViewMap {
    /// `samples`: (disk position, values) pairs, every value vector of length `values`.
    /// `None` without samples.
    pub fn resample(samples: &[([f64; 2], Vec<f64>)], values: usize, size: usize) -> Option<ViewMap> {
        if samples.is_empty() || size < 2 {
            return None;
        }
        let spacing = (std::f64::consts::PI / samples.len() as f64).sqrt();
        let mut texels = vec![0.0; size * size * values];
        let mut out = vec![0.0; values];
        for ty in 0..size {
            for tx in 0..size {
                let x = texel_position(tx, ty, size);
                fit_at(x, samples, spacing * FIRST_SUPPORT_SPACINGS, &mut out);
                texels[(ty * size + tx) * values..][..values].copy_from_slice(&out);
            }
        }
        Some(ViewMap { size, values, texels })
    }

    pub fn values(&self) -> usize {
        self.values
    }

    /// The values toward a direction in the local frame (upper hemisphere).
    pub fn at_direction(&self, local_dir: [f64; 3], out: &mut [f64]) -> bool {
        match disk_from_direction(local_dir) {
            Some(p) => {
                self.at_disk(p, out);
                true
            }
            None => false,
        }
    }

    /// Bilinear between the texels around disk position `p`.
    pub fn at_disk(&self, p: [f64; 2], out: &mut [f64]) {
        bilinear(&self.texels, self.size, self.values, p, out);
    }

    pub fn size(&self) -> usize {
        self.size
    }

    /// `size × size` texels, row-major, `values` each.
    pub fn texels(&self) -> &[f64] {
        &self.texels
    }
}

/// Bilinear between the texels (`size × size`, `values` each, row-major) around disk
/// position `p`: the live view map's read and the SLF file's, alike.
pub fn bilinear<T: Copy + Into<f64>>(texels: &[T], size: usize, values: usize, p: [f64; 2], out: &mut [f64]) {
    let s = size as f64;
    let fx = ((p[0] + 1.0) * 0.5 * (s - 1.0)).clamp(0.0, s - 1.0);
    let fy = ((p[1] + 1.0) * 0.5 * (s - 1.0)).clamp(0.0, s - 1.0);
    let (x0, y0) = ((fx.floor() as usize).min(size - 2), (fy.floor() as usize).min(size - 2));
    let (ax, ay) = (fx - x0 as f64, fy - y0 as f64);
    out.iter_mut().for_each(|o| *o = 0.0);
    for (dx, dy, w) in [(0, 0, (1.0 - ax) * (1.0 - ay)), (1, 0, ax * (1.0 - ay)), (0, 1, (1.0 - ax) * ay), (1, 1, ax * ay)] {
        let t = &texels[((y0 + dy) * size + x0 + dx) * values..][..values];
        for (o, v) in out.iter_mut().zip(t) {
            *o += w * (*v).into();
        }
    }
}

/// Texel centres span [−1, 1]² corner to corner, so the bilinear read reaches the rim.
fn texel_position(tx: usize, ty: usize, size: usize) -> [f64; 2] {
    let step = 2.0 / (size - 1) as f64;
    [-1.0 + tx as f64 * step, -1.0 + ty as f64 * step]
}

fn fit_at(x: [f64; 2], samples: &[([f64; 2], Vec<f64>)], first_support: f64, out: &mut [f64]) {
    let mut support = first_support;
    loop {
        let inside = samples.iter().filter(|(p, _)| dist(*p, x) < support).count();
        // The whole disk is 2 across: past that every sample is in.
        if inside >= MIN_SAMPLES.min(samples.len()) || support > 4.0 {
            break;
        }
        support *= SUPPORT_GROWTH;
    }
    let mut a = Matrix3::<f64>::zeros();
    let mut wsum = 0.0;
    let mut centroid = [0.0; 2];
    out.iter_mut().for_each(|o| *o = 0.0);
    let mut rhs = vec![Vector3::zeros(); out.len()];
    for (p, v) in samples {
        let w = wendland_c2(dist(*p, x), support);
        if w <= 0.0 {
            continue;
        }
        let b = Vector3::new(1.0, (p[0] - x[0]) / support, (p[1] - x[1]) / support);
        a += w * b * b.transpose();
        wsum += w;
        centroid[0] += w * p[0];
        centroid[1] += w * p[1];
        for (r, value) in rhs.iter_mut().zip(v) {
            *r += w * value * b;
        }
    }
    if wsum <= 0.0 {
        return;
    }
    let eig = a.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    // A texel off to one side of its samples (past the rim of the directions seen)
    // would take the slope far beyond the data: there the weighted mean is safer.
    let offset = dist([centroid[0] / wsum, centroid[1] / wsum], x) / support;
    let solved = offset < MAX_CENTROID_OFFSET && lo > MIN_CONDITION * hi && a.cholesky().map(|chol| {
        for (o, r) in out.iter_mut().zip(&rhs) {
            *o = chol.solve(r)[0];
        }
    }).is_some();
    if !solved {
        for (o, r) in out.iter_mut().zip(&rhs) {
            *o = r[0] / wsum;
        }
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}
