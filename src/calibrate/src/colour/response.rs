//! The response of one primary from its ramp: each sample's light projected onto the
//! primary's full-drive colour (so all three camera channels count), a weighted monotone
//! fit (pool adjacent violators: `g` must be invertible, and the knee's flat steps are
//! real), the 256-entry table by linear interpolation between the fitted samples, and
//! the seed's quadratic over the same samples. Before the monotone fit a dense ramp is
//! smoothed by a local quadratic over a few drive steps: a table of raw samples would
//! carry every sample's noise into `g⁻¹`.

use super::{PatchMeasurement, MIN_RAMP_SAMPLES};
use crate::error::CalibrateError;
use nalgebra::{Matrix3, Vector3};
use vilcap_scene::calibration::DRIVE_LEVELS;

const PRIMARIES: [&str; 3] = ["red", "green", "blue"];

/// One primary's fit: its table, and per ramp sample (drive, raw level) with the fitted
/// level at that drive, both relative to full drive.
#[derive(Debug, Clone)]
pub(crate) struct PrimaryFit {
    pub table: Vec<f64>,
    pub raw: Vec<(f64, f64)>,
    pub fitted: Vec<f64>,
    pub pooled: usize,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Weighted pool-adjacent-violators over values in drive order: the non-decreasing
/// sequence closest in weighted least squares. Returns it and how many samples were
/// pooled with a neighbour.
pub(crate) fn monotone_fit(values: &[f64], weights: &[f64]) -> (Vec<f64>, usize) {
    // Blocks of (mean, weight, count).
    let mut blocks: Vec<(f64, f64, usize)> = Vec::with_capacity(values.len());
    for (v, w) in values.iter().zip(weights) {
        blocks.push((*v, *w, 1));
        while blocks.len() >= 2 && blocks[blocks.len() - 2].0 > blocks[blocks.len() - 1].0 {
            let (b, a) = (blocks.pop().unwrap_or_default(), blocks.pop().unwrap_or_default());
            let w = a.1 + b.1;
            let mean = if w > 0.0 { (a.0 * a.1 + b.0 * b.1) / w } else { 0.5 * (a.0 + b.0) };
            blocks.push((mean, w, a.2 + b.2));
        }
    }
    let pooled = blocks.iter().filter(|b| b.2 > 1).map(|b| b.2).sum();
    (blocks.iter().flat_map(|b| std::iter::repeat_n(b.0, b.2)).collect(), pooled)
}

/// Half-width (in drive) of the local fit that smooths a dense ramp: four drive steps,
/// so a full sweep averages nine neighbours while a curve like `v^2.2` is followed to
/// ~1e-5 of its level; a sparse ramp (no two neighbours that close) is left as measured.
pub const SMOOTHING_HALF_WIDTH_DRIVE: f64 = 4.0 / 255.0;

/// Each point replaced by a weighted quadratic through its neighbours within
/// `SMOOTHING_HALF_WIDTH_DRIVE` (tricube in distance times the point's own weight),
/// evaluated at the point: the noise averaged, the curve kept.
pub(crate) fn local_quadratic(xs: &[f64], ys: &[f64], ws: &[f64]) -> Vec<f64> {
    let h = SMOOTHING_HALF_WIDTH_DRIVE * (1.0 + 1e-9);
    (0..xs.len())
        .map(|j| {
            let x0 = xs[j];
            let mut ata = Matrix3::<f64>::zeros();
            let mut atb = Vector3::<f64>::zeros();
            let mut n = 0;
            for i in 0..xs.len() {
                let d = (xs[i] - x0).abs();
                if d > h {
                    continue;
                }
                let t = 1.0 - (d / (h * 1.5)).powi(3);
                let w = ws[i] * t * t * t;
                let row = Vector3::new(1.0, xs[i] - x0, (xs[i] - x0).powi(2));
                ata += row * row.transpose() * w;
                atb += row * (ys[i] * w);
                n += 1;
            }
            if n < 5 {
                return ys[j];
            }
            ata.lu().solve(&atb).map_or(ys[j], |a| a.x)
        })
        .collect()
}

/// Linear interpolation of increasing `xs` → `ys` at `x` (held at the ends).
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|v| *v < x);
    if i == 0 {
        return ys[0];
    }
    if i >= xs.len() {
        return ys[ys.len() - 1];
    }
    let (x0, x1) = (xs[i - 1], xs[i]);
    if x1 > x0 { ys[i - 1] + (x - x0) / (x1 - x0) * (ys[i] - ys[i - 1]) } else { ys[i] }
}

pub(crate) fn fit_primary(c: usize, ramp: &[PatchMeasurement], black: &PatchMeasurement) -> Result<PrimaryFit, CalibrateError> {
    let name = PRIMARIES[c];
    if ramp.len() < MIN_RAMP_SAMPLES {
        return Err(CalibrateError::TooFewSamples { input: format!("ramps[{c}] ({name})"), found: ramp.len(), need: MIN_RAMP_SAMPLES });
    }
    let b = black.counts_per_sec_rgb;
    let above = |p: &PatchMeasurement| [0, 1, 2].map(|r| p.counts_per_sec_rgb[r] - b[r]);
    // The primary's colour at full drive (the mean of every full-drive sample).
    let full: Vec<&PatchMeasurement> = ramp.iter().filter(|p| p.drive_rgb[c] == 1.0).collect();
    if full.is_empty() {
        return Err(CalibrateError::invalid(format!("ramps[{c}]"), format!("the {name} ramp has no sample at full drive (1.0): the table's scale is its light")));
    }
    let m = [0, 1, 2].map(|r| full.iter().map(|p| above(p)[r]).sum::<f64>() / full.len() as f64);
    let mm = dot(m, m);
    if !(mm > 0.0 && m.iter().copied().fold(f64::MIN, f64::max) > 0.0) {
        return Err(CalibrateError::Unphysical { quantity: "projector response", reason: format!("the {name} primary at full drive shows no light above black ({m:?} counts/s)") });
    }
    // Raw level and its variance per sample; the black's variance counts in each.
    let known = ramp.iter().any(|p| p.variance_rgb.iter().any(|v| *v > 0.0));
    let mut samples: Vec<(f64, f64, f64)> = ramp
        .iter()
        .map(|p| {
            let level = dot(m, above(p)) / mm;
            let var = (0..3).map(|r| m[r] * m[r] * (p.variance_rgb[r] + black.variance_rgb[r])).sum::<f64>() / (mm * mm);
            (p.drive_rgb[c], level, var)
        })
        .collect();
    // Drive 0 is black by definition: an anchor at level 0 with the black's variance.
    let var0 = (0..3).map(|r| m[r] * m[r] * black.variance_rgb[r]).sum::<f64>() / (mm * mm);
    samples.push((0.0, 0.0, var0));
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let floor = samples.iter().map(|s| s.2).filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min);
    let weight = |var: f64| if !known { 1.0 } else if var > 0.0 { 1.0 / var } else { 1.0 / floor };
    // One point per distinct drive (weighted mean), then the monotone fit.
    let (mut xs, mut ys, mut ws) = (Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new());
    for (x, y, var) in &samples {
        let w = weight(*var);
        match xs.last() {
            Some(last) if *last == *x => {
                let (ly, lw) = (ys.last_mut(), ws.last_mut());
                if let (Some(ly), Some(lw)) = (ly, lw) {
                    *ly = (*ly * *lw + y * w) / (*lw + w);
                    *lw += w;
                }
            }
            _ => {
                xs.push(*x);
                ys.push(*y);
                ws.push(w);
            }
        }
    }
    let smoothed = local_quadratic(&xs, &ys, &ws);
    let (fitted, pooled) = monotone_fit(&smoothed, &ws);
    let fitted: Vec<f64> = fitted.into_iter().map(|v| v.max(0.0)).collect();
    let top = interpolate(&xs, &fitted, 1.0);
    if !(top > 0.0) {
        return Err(CalibrateError::Unphysical { quantity: "projector response", reason: format!("the {name} primary's fitted response is 0 at full drive") });
    }
    let mut table: Vec<f64> = (0..DRIVE_LEVELS).map(|k| interpolate(&xs, &fitted, k as f64 / (DRIVE_LEVELS - 1) as f64) / top).collect();
    table[0] = 0.0;
    table[DRIVE_LEVELS - 1] = 1.0;
    // Interpolating a pooled (flat) run can round one entry below the last.
    for k in 1..DRIVE_LEVELS {
        table[k] = table[k].max(table[k - 1]);
    }
    let raw: Vec<(f64, f64)> = ramp.iter().map(|p| (p.drive_rgb[c], dot(m, above(p)) / mm / top)).collect();
    let fitted_at = raw.iter().map(|(x, _)| interpolate(&xs, &fitted, *x) / top).collect();
    Ok(PrimaryFit { table, raw, fitted: fitted_at, pooled })
}

/// The seed's model (§5.2.3): per primary `ĝ(x) = α₁ x² + α₂ x + α₃`, fitted by least
/// squares to the same relative levels. Kept to print beside `g`: it is what the seed
/// inverted in hardware, and it misses the knee.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedQuadratic {
    /// `[α₁, α₂, α₃]` per primary (R, G, B).
    pub coefficients: [[f64; 3]; 3],
}

impl SeedQuadratic {
    pub(crate) fn fit(primaries: &[PrimaryFit]) -> Result<SeedQuadratic, CalibrateError> {
        let mut coefficients = [[0.0; 3]; 3];
        for (c, p) in primaries.iter().enumerate().take(3) {
            let mut ata = Matrix3::<f64>::zeros();
            let mut atb = Vector3::<f64>::zeros();
            for (x, y) in &p.raw {
                let row = Vector3::new(x * x, *x, 1.0);
                ata += row * row.transpose();
                atb += row * *y;
            }
            let a = ata.lu().solve(&atb).ok_or_else(|| CalibrateError::Unphysical {
                quantity: "seed quadratic",
                reason: format!("the {} ramp's drives do not determine a quadratic (fewer than three distinct drives)", PRIMARIES[c]),
            })?;
            coefficients[c] = [a.x, a.y, a.z];
        }
        Ok(SeedQuadratic { coefficients })
    }

    /// The quadratic's level for `drive` on primary `c` (0 = R, 1 = G, 2 = B).
    pub fn level(&self, c: usize, drive: f64) -> f64 {
        let [a, b, k] = self.coefficients[c.min(2)];
        (a * drive + b) * drive + k
    }

    /// The drive in `[0, 1]` whose quadratic level is `level`: the positive root the seed
    /// took in its shader, clamped to the drive range (`None` where the quadratic never
    /// reaches `level` on `[0, 1]`).
    pub fn inverse(&self, c: usize, level: f64) -> Option<f64> {
        let [a, b, k] = self.coefficients[c.min(2)];
        let k = k - level;
        let root = if a.abs() < 1e-12 {
            if b == 0.0 {
                return None;
            }
            -k / b
        } else {
            let disc = b * b - 4.0 * a * k;
            if disc < 0.0 {
                return None;
            }
            (-b + disc.sqrt()) / (2.0 * a)
        };
        root.is_finite().then(|| root.clamp(0.0, 1.0))
    }
}
