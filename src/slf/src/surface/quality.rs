//! The data-driven quality heuristic ψ (seed §3.5) and the next-best view from it.
//!
//! Per vertex, two parts, combined as `ψ = √(ψ_p² + ψ_h²)`:
//!
//! - `ψ_p`, how much the newest images still surprised the fit: each time the vertex is
//!   seen, the relative innovation `‖y − ŷ‖ / ‖y‖` of its sample against what the field
//!   predicted just before taking it (1 where it predicted nothing), smoothed
//!   exponentially (the seed tracks the online SVD's projection error `‖p‖`; the
//!   innovation is the same question asked of either representation).
//! - `ψ_h(ω)`, how thinly the vertex's hemisphere is sampled toward `ω`: the angle to
//!   the nearest direction it was seen from, over a reference angle, capped at 1 (the
//!   seed uses the areas of the Delaunay triangles of the sampled directions; the
//!   nearest-sample angle measures the same density without a triangulation).
//!
//! A triangle's ψ is its corners' mean. A candidate view's score is the sum of ψ over
//! the vertices that face its camera — what a new image from there would teach.
//!
//! The SLF file stores ψ per vertex without a view ([`QualityTracker::vertex_quality`]):
//! `ψ_p` as it is, and `ψ̄_h`, the mean of `ψ_h(ω)` over the hemisphere's directions at
//! least `min_cos_view` above the horizon, uniformly in solid angle (the fixed set
//! [`hemisphere_directions`]), and `ψ_h(ω)` at each of those directions (version 3), from
//! which a viewer takes ψ toward its eye; [`file_quality`] combines camera positions.

use super::error::SlfError;
use super::geometry::SurfaceGeometry;
use super::VertexView;
use crate::format::{DirectionalPsiH, VertexQuality};
use crate::wls::{centres, direction_from_disk, Layout};

/// Rings of the concentric layout whose disk points are `ψ̄_h`'s directions.
const HEMISPHERE_RINGS: usize = 6;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityConfig {
    /// Weight of the newest innovation in `ψ_p`'s exponential smoothing.
    pub smoothing: f64,
    /// The angle at which `ψ_h` reaches 1.
    pub reference_angle_rad: f64,
    /// The least cosine between a vertex's normal and the direction to a candidate's
    /// camera for the vertex to count toward its score.
    pub min_cos_view: f64,
}

impl Default for QualityConfig {
    fn default() -> Self {
        QualityConfig { smoothing: 0.5, reference_angle_rad: 20f64.to_radians(), min_cos_view: 0.1 }
    }
}

pub struct QualityTracker {
    geometry: SurfaceGeometry,
    config: QualityConfig,
    psi_p: Vec<f64>,
    /// Per vertex, the local directions it was seen from.
    seen_from: Vec<Vec<[f64; 3]>>,
    /// [`hemisphere_directions`] for this config.
    hemisphere: Vec<[f64; 3]>,
    /// Per vertex and hemisphere direction (index `vertex · directions + k`), the
    /// largest cosine to a direction the vertex was seen from (−1: none yet).
    nearest_cos: Vec<f64>,
}

/// The local directions (z the normal) `ψ̄_h` averages over: the points of the
/// concentric layout of 6 rings on Lambert's equal-area disk (so each stands for about
/// the same solid angle), lifted to the hemisphere, that are at least `min_cos_view`
/// above the horizon — 95 for the default 0.1.
pub fn hemisphere_directions(min_cos_view: f64) -> Vec<[f64; 3]> {
    let points = centres(Layout::ConcentricDisk { rings: HEMISPHERE_RINGS }).expect("a fixed, valid layout");
    points.into_iter().map(direction_from_disk).filter(|d| d[2] >= min_cos_view).collect()
}

/// The quality of the SLF summed over camera positions, as the file stores it: per
/// vertex, `ψ_p` and `ψ̄_h` each the largest over `trackers` (one per position), and
/// `ψ = √(ψ_p² + ψ̄_h²)` of those. The sum is only as good as its worst part: a part
/// that has not seen a vertex leaves that part's light out there, however well the
/// others sampled it. `None` without a tracker or when their vertex counts differ.
///
/// ψ_h per hemisphere direction goes with it, likewise the largest over `trackers`
/// (all trackers share the directions when their configs agree; otherwise none is
/// stored).
pub fn file_quality<'a>(trackers: impl IntoIterator<Item = &'a QualityTracker>) -> Option<VertexQuality> {
    let mut worst: Option<Vec<(f64, f64)>> = None;
    let mut directional: Option<(Vec<[f64; 3]>, Vec<f64>)> = None;
    let mut directions_agree = true;
    for tracker in trackers {
        let q = tracker.vertex_quality();
        let (directions, psi_h) = tracker.directional_psi_h();
        match &mut worst {
            None => {
                worst = Some(q);
                directional = Some((directions, psi_h));
            }
            Some(w) if w.len() == q.len() => {
                for (a, b) in w.iter_mut().zip(q) {
                    *a = (a.0.max(b.0), a.1.max(b.1));
                }
                match &mut directional {
                    Some((d, h)) if *d == directions => h.iter_mut().zip(psi_h).for_each(|(a, b)| *a = a.max(b)),
                    _ => directions_agree = false,
                }
            }
            Some(_) => return None,
        }
    }
    let mut quality = worst.map(|w| VertexQuality::from_parts(w.into_iter().map(Some)))?;
    if let (true, Some((directions, psi_h))) = (directions_agree, directional) {
        if !directions.is_empty() {
            quality.directional = Some(DirectionalPsiH { directions: directions.iter().map(|d| d.map(|x| x as f32)).collect(), psi_h: psi_h.into_iter().map(|h| h as f32).collect() });
        }
    }
    Some(quality)
}

impl QualityTracker {
    pub fn new(geometry: SurfaceGeometry, config: QualityConfig) -> Result<QualityTracker, SlfError> {
        let ok = config.smoothing > 0.0 && config.smoothing <= 1.0 && config.reference_angle_rad > 0.0 && config.reference_angle_rad.is_finite() && config.min_cos_view < 1.0;
        if !ok {
            return Err(SlfError::Config(format!("quality {config:?}: smoothing in (0, 1], a positive reference angle, min_cos_view below 1")));
        }
        let n = geometry.vertex_count();
        let hemisphere = hemisphere_directions(config.min_cos_view);
        let nearest_cos = vec![-1.0; n * hemisphere.len()];
        Ok(QualityTracker { geometry, config, psi_p: vec![1.0; n], seen_from: vec![Vec::new(); n], hemisphere, nearest_cos })
    }

    /// Take in an image's samples, with `predicted(vertex)` the field's radiance toward
    /// the image's camera before the image went in.
    pub fn observe(&mut self, view: &VertexView, mut predicted: impl FnMut(usize) -> Option<[f64; 3]>) -> Result<(), SlfError> {
        view.check(self.geometry.vertex_count())?;
        let a = self.config.smoothing;
        for vertex in 0..self.geometry.vertex_count() {
            if !view.seen[vertex] {
                continue;
            }
            let Some(dir) = self.geometry.frames[vertex].view_direction(self.geometry.positions_m[vertex], view.eye_m) else { continue };
            if dir[2] <= 0.0 {
                continue;
            }
            let y = view.radiance[vertex];
            let norm = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
            let innovation = match predicted(vertex) {
                Some(p) if norm > 0.0 => (((p[0] - y[0]).powi(2) + (p[1] - y[1]).powi(2) + (p[2] - y[2]).powi(2)).sqrt() / norm).min(1.0),
                Some(_) => 0.0,
                None => 1.0,
            };
            self.psi_p[vertex] = (1.0 - a) * self.psi_p[vertex] + a * innovation;
            self.seen_from[vertex].push(dir);
            let k = self.hemisphere.len();
            for (best, h) in self.nearest_cos[vertex * k..][..k].iter_mut().zip(&self.hemisphere) {
                *best = best.max(dir[0] * h[0] + dir[1] * h[1] + dir[2] * h[2]);
            }
        }
        Ok(())
    }

    /// `ψ` of a vertex toward `eye_m`; `None` when the vertex faces away.
    pub fn psi(&self, vertex: usize, eye_m: [f64; 3]) -> Option<f64> {
        let dir = self.geometry.frames.get(vertex)?.view_direction(self.geometry.positions_m[vertex], eye_m)?;
        if dir[2] < self.config.min_cos_view {
            return None;
        }
        let nearest_cos = self.seen_from[vertex].iter().map(|s| s[0] * dir[0] + s[1] * dir[1] + s[2] * dir[2]).fold(-1.0f64, f64::max);
        let psi_h = self.psi_h(nearest_cos);
        Some((self.psi_p[vertex].powi(2) + psi_h * psi_h).sqrt())
    }

    /// `ψ_h` toward a direction whose nearest sample is at cosine `nearest_cos`.
    fn psi_h(&self, nearest_cos: f64) -> f64 {
        (nearest_cos.clamp(-1.0, 1.0).acos() / self.config.reference_angle_rad).min(1.0)
    }

    /// Per vertex, `(ψ_p, ψ̄_h)`: what the SLF file stores (see the module's text).
    /// Both in [0, 1]; (1, 1) for a vertex never seen.
    pub fn vertex_quality(&self) -> Vec<(f64, f64)> {
        let k = self.hemisphere.len();
        (0..self.geometry.vertex_count())
            .map(|v| {
                let psi_h = if k == 0 { 1.0 } else { self.nearest_cos[v * k..][..k].iter().map(|c| self.psi_h(*c)).sum::<f64>() / k as f64 };
                (self.psi_p[v], psi_h)
            })
            .collect()
    }

    /// The hemisphere's directions and, per vertex and direction (index
    /// `vertex · directions + k`), `ψ_h` toward it: what the file stores so a viewer
    /// shows ψ toward its eye. 1 for a vertex never seen.
    pub fn directional_psi_h(&self) -> (Vec<[f64; 3]>, Vec<f64>) {
        (self.hemisphere.clone(), self.nearest_cos.iter().map(|c| self.psi_h(*c)).collect())
    }

    /// Per triangle, its corners' mean `ψ` toward `eye_m` (0 where no corner faces it):
    /// what a viewer overlays.
    pub fn triangle_psi(&self, eye_m: [f64; 3]) -> Vec<f64> {
        self.geometry
            .triangles
            .iter()
            .map(|t| {
                let values: Vec<f64> = t.iter().filter_map(|v| self.psi(*v as usize, eye_m)).collect();
                if values.is_empty() { 0.0 } else { values.iter().sum::<f64>() / values.len() as f64 }
            })
            .collect()
    }

    /// What an image from a camera at `eye_m` would add: `Σ ψ` over the vertices facing it.
    pub fn view_score(&self, eye_m: [f64; 3]) -> f64 {
        (0..self.geometry.vertex_count()).filter_map(|v| self.psi(v, eye_m)).sum()
    }
}
