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

use super::error::SlfError;
use super::geometry::SurfaceGeometry;
use super::VertexView;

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
}

impl QualityTracker {
    pub fn new(geometry: SurfaceGeometry, config: QualityConfig) -> Result<QualityTracker, SlfError> {
        let ok = config.smoothing > 0.0 && config.smoothing <= 1.0 && config.reference_angle_rad > 0.0 && config.reference_angle_rad.is_finite() && config.min_cos_view < 1.0;
        if !ok {
            return Err(SlfError::Config(format!("quality {config:?}: smoothing in (0, 1], a positive reference angle, min_cos_view below 1")));
        }
        let n = geometry.vertex_count();
        Ok(QualityTracker { geometry, config, psi_p: vec![1.0; n], seen_from: vec![Vec::new(); n] })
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
        let psi_h = (nearest_cos.clamp(-1.0, 1.0).acos() / self.config.reference_angle_rad).min(1.0);
        Some((self.psi_p[vertex].powi(2) + psi_h * psi_h).sqrt())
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
