//! The optional per-vertex quality atlas (format version 2): the data-driven quality
//! heuristic ψ (`crate::surface::QualityTracker`) as the SLF's writer last had it,
//! ψ = √(ψ_p² + ψ_h²) with its two parts, so a viewer can show where the SLF needs
//! more images without the capture's state.
//!
//! Per vertex, unitless: ψ_p in [0, 1] (the smoothed relative innovation), ψ_h in
//! [0, 1] (the hemisphere's sampling gap, averaged over the hemisphere), ψ in [0, √2]
//! (√2: never seen). NaN in a channel: not known for that vertex.
//!
//! Version 3 may add ψ_h per hemisphere direction ([`DirectionalPsiH`]), so a viewer
//! shows ψ toward its eye as the seed's heuristic ψ(s, t, θ, φ) is, not only its
//! average over the hemisphere.

/// ψ per vertex, as the file stores it (f32). Index: the vertex.
#[derive(Debug, Clone)]
pub struct VertexQuality {
    pub psi: Vec<f32>,
    pub psi_p: Vec<f32>,
    pub psi_h: Vec<f32>,
    /// ψ_h toward each of a fixed set of directions (version 3; `None`: not stored).
    pub directional: Option<DirectionalPsiH>,
}

/// ψ_h(ω) at `directions` (unit, in each vertex's local frame, z the normal): index
/// `vertex · directions + k`, in [0, 1] or NaN. ψ toward a view is
/// `√(ψ_p² + ψ_h(ω_k)²)` at the direction `ω_k` nearest the view's.
#[derive(Debug, Clone)]
pub struct DirectionalPsiH {
    pub directions: Vec<[f32; 3]>,
    pub psi_h: Vec<f32>,
}

/// The largest ψ: both parts at 1 (a vertex never seen).
pub const PSI_MAX: f64 = std::f64::consts::SQRT_2;

/// How far a stored ψ may be from `√(ψ_p² + ψ_h²)` of its stored parts (f32 rounding).
const CONSISTENCY: f64 = 1e-5;

/// Bit for bit: NaN equals NaN with the same payload.
impl PartialEq for VertexQuality {
    fn eq(&self, other: &Self) -> bool {
        let same = |a: &[f32], b: &[f32]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        let directional = match (&self.directional, &other.directional) {
            (None, None) => true,
            (Some(a), Some(b)) => a.directions == b.directions && same(&a.psi_h, &b.psi_h),
            _ => false,
        };
        same(&self.psi, &other.psi) && same(&self.psi_p, &other.psi_p) && same(&self.psi_h, &other.psi_h) && directional
    }
}

impl VertexQuality {
    /// From the parts per vertex (`None`: not known), ψ computed in f64 and all three
    /// stored as f32.
    pub fn from_parts(parts: impl IntoIterator<Item = Option<(f64, f64)>>) -> VertexQuality {
        let mut q = VertexQuality { psi: Vec::new(), psi_p: Vec::new(), psi_h: Vec::new(), directional: None };
        for part in parts {
            let (p, h) = part.unwrap_or((f64::NAN, f64::NAN));
            q.psi.push((p * p + h * h).sqrt() as f32);
            q.psi_p.push(p as f32);
            q.psi_h.push(h as f32);
        }
        q
    }

    pub fn vertex_count(&self) -> usize {
        self.psi.len()
    }

    /// ψ of `vertex` toward the local direction `view` (unit, z the normal): with
    /// [`DirectionalPsiH`], from ψ_h at the stored direction nearest `view`; without,
    /// the stored ψ. NaN: not known.
    pub fn psi_toward(&self, vertex: usize, view: [f64; 3]) -> f32 {
        let Some(d) = &self.directional else { return self.psi.get(vertex).copied().unwrap_or(f32::NAN) };
        let k = d.directions.len();
        let dot = |u: &[f32; 3]| u.iter().zip(&view).map(|(x, y)| *x as f64 * y).sum::<f64>();
        let nearest = d.directions.iter().map(dot).enumerate().max_by(|a, b| a.1.total_cmp(&b.1)).map(|(i, _)| i);
        match (nearest, self.psi_p.get(vertex)) {
            (Some(i), Some(p)) => {
                let h = d.psi_h[vertex * k + i] as f64;
                ((*p as f64).powi(2) + h * h).sqrt() as f32
            }
            _ => f32::NAN,
        }
    }

    /// Why these values are not a quality atlas of `vertices` vertices: lengths, a value
    /// outside its range (neither NaN nor within it), or a ψ that is not its parts'.
    pub fn check(&self, vertices: usize) -> Result<(), String> {
        for (name, v) in [("psi", &self.psi), ("psi_p", &self.psi_p), ("psi_h", &self.psi_h)] {
            if v.len() != vertices {
                return Err(format!("channel {name} has {} values for {vertices} vertices", v.len()));
            }
        }
        for vertex in 0..vertices {
            let (psi, p, h) = (self.psi[vertex] as f64, self.psi_p[vertex] as f64, self.psi_h[vertex] as f64);
            for (name, value, max) in [("ψ", psi, PSI_MAX), ("ψ_p", p, 1.0), ("ψ_h", h, 1.0)] {
                if !value.is_nan() && !(0.0..=max * (1.0 + CONSISTENCY)).contains(&value) {
                    return Err(format!("vertex {vertex}: {name} = {value} is outside [0, {max:.6}] (and not NaN)"));
                }
            }
            let parts = (p * p + h * h).sqrt();
            if !(psi.is_nan() || parts.is_nan()) && (psi - parts).abs() > CONSISTENCY * (1.0 + psi) {
                return Err(format!("vertex {vertex}: ψ = {psi} is not √(ψ_p² + ψ_h²) = {parts} of its ψ_p = {p}, ψ_h = {h}"));
            }
        }
        if let Some(d) = &self.directional {
            if d.directions.is_empty() || d.psi_h.len() != vertices * d.directions.len() {
                return Err(format!("directional ψ_h has {} values for {vertices} vertices × {} directions", d.psi_h.len(), d.directions.len()));
            }
            let unit = |v: &[f32; 3]| ((v[0] as f64).hypot(v[1] as f64).hypot(v[2] as f64) - 1.0).abs() < 1e-4;
            if let Some(k) = d.directions.iter().position(|v| !unit(v)) {
                return Err(format!("direction {k} of the directional ψ_h is not a unit vector"));
            }
            if let Some(i) = d.psi_h.iter().position(|h| !h.is_nan() && !(0.0..=1.0 + CONSISTENCY as f32).contains(h)) {
                return Err(format!("vertex {}, direction {}: ψ_h = {} is outside [0, 1] (and not NaN)", i / d.directions.len(), i % d.directions.len(), d.psi_h[i]));
            }
        }
        Ok(())
    }
}
