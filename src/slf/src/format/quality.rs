//! The optional per-vertex quality atlas (format version 2): the data-driven quality
//! heuristic ψ (`crate::surface::QualityTracker`) as the SLF's writer last had it,
//! ψ = √(ψ_p² + ψ_h²) with its two parts, so a viewer can show where the SLF needs
//! more images without the capture's state.
//!
//! Per vertex, unitless: ψ_p in [0, 1] (the smoothed relative innovation), ψ_h in
//! [0, 1] (the hemisphere's sampling gap, averaged over the hemisphere), ψ in [0, √2]
//! (√2: never seen). NaN in a channel: not known for that vertex.

/// ψ per vertex, as the file stores it (f32). Index: the vertex.
#[derive(Debug, Clone)]
pub struct VertexQuality {
    pub psi: Vec<f32>,
    pub psi_p: Vec<f32>,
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
        same(&self.psi, &other.psi) && same(&self.psi_p, &other.psi_p) && same(&self.psi_h, &other.psi_h)
    }
}

impl VertexQuality {
    /// From the parts per vertex (`None`: not known), ψ computed in f64 and all three
    /// stored as f32.
    pub fn from_parts(parts: impl IntoIterator<Item = Option<(f64, f64)>>) -> VertexQuality {
        let mut q = VertexQuality { psi: Vec::new(), psi_p: Vec::new(), psi_h: Vec::new() };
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
        Ok(())
    }
}
