//! Where the centres sit on the unit disk: a square grid, concentric rings of nearly
//! equal area, and jittered versions of both (a seeded offset of up to 30 % of the
//! spacing, so that centres do not line up with a regular view pattern).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::error::WlsError;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// Grid points inside the disk (and within half a spacing of its rim), `n` per
    /// diameter.
    Grid { per_diameter: usize },
    /// The centre and `rings` rings; ring k has about 2πk points, so cells are of
    /// nearly equal area.
    ConcentricDisk { rings: usize },
    JitteredGrid { per_diameter: usize, seed: u64 },
    JitteredConcentricDisk { rings: usize, seed: u64 },
}

impl Layout {
    /// The spacing between neighbouring centres (disk units).
    pub fn spacing(&self) -> f64 {
        match *self {
            Layout::Grid { per_diameter } | Layout::JitteredGrid { per_diameter, .. } => 2.0 / per_diameter.max(1) as f64,
            Layout::ConcentricDisk { rings } | Layout::JitteredConcentricDisk { rings, .. } => 1.0 / rings.max(1) as f64,
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Layout::Grid { .. } => "grid",
            Layout::ConcentricDisk { .. } => "concentric",
            Layout::JitteredGrid { .. } => "jittered_grid",
            Layout::JitteredConcentricDisk { .. } => "jittered_concentric",
        }
    }
}

pub fn centres(layout: Layout) -> Result<Vec<[f64; 2]>, WlsError> {
    let spacing = layout.spacing();
    let mut out = Vec::new();
    match layout {
        Layout::Grid { per_diameter } | Layout::JitteredGrid { per_diameter, .. } => {
            for i in 0..per_diameter {
                for j in 0..per_diameter {
                    let p = [-1.0 + (i as f64 + 0.5) * spacing, -1.0 + (j as f64 + 0.5) * spacing];
                    if (p[0] * p[0] + p[1] * p[1]).sqrt() <= 1.0 + 0.5 * spacing {
                        out.push(p);
                    }
                }
            }
        }
        Layout::ConcentricDisk { rings } | Layout::JitteredConcentricDisk { rings, .. } => {
            out.push([0.0, 0.0]);
            for k in 1..=rings {
                let r = k as f64 * spacing;
                let count = (2.0 * std::f64::consts::PI * k as f64).round() as usize;
                for m in 0..count {
                    // Alternate rings are offset by half a step, so rings do not align.
                    let phi = (m as f64 + 0.5 * (k % 2) as f64) / count as f64 * 2.0 * std::f64::consts::PI;
                    out.push([r * phi.cos(), r * phi.sin()]);
                }
            }
        }
    }
    if let Layout::JitteredGrid { seed, .. } | Layout::JitteredConcentricDisk { seed, .. } = layout {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for p in out.iter_mut() {
            p[0] += 0.3 * spacing * rng.random_range(-1.0..1.0);
            p[1] += 0.3 * spacing * rng.random_range(-1.0..1.0);
        }
    }
    if out.is_empty() {
        return Err(WlsError::Layout(0));
    }
    Ok(out)
}
