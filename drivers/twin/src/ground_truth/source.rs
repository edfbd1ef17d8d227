//! Where the light comes from: anything that can give the average radiance over a
//! lat-long cell of the probe frame (convention.rs: u = (φ + π)/2π, v = θ/π).

use vilcap_scene::probe::{AnalyticProbe, LatLongProbe};

use super::light_grid::cell_direction_integral;

pub trait ProbeSource {
    /// Rows of the source's own grid; `None` for a formula (any resolution).
    fn native_rows(&self) -> Option<usize>;
    /// Solid-angle-weighted average radiance over u ∈ [u0, u1), v ∈ [v0, v1).
    fn cell_average(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> [f64; 3];
    /// Radiance toward probe-frame direction `d_probe` (what a mirror shows). The
    /// default reads a vanishing cell at the direction, which for a texel grid is the
    /// texel it falls in.
    fn radiance_toward(&self, d_probe: [f64; 3]) -> [f64; 3] {
        let Some((u, v)) = vilcap_scene::probe::uv_from_direction(d_probe) else { return [0.0; 3] };
        let (v0, v1) = if v >= 1.0 { (1.0 - 1e-12, 1.0) } else { (v, (v + 1e-12).min(1.0)) };
        let (u0, u1) = if u + 1e-12 >= 1.0 { (1.0 - 1e-12, 1.0) } else { (u, u + 1e-12) };
        self.cell_average(u0, u1, v0, v1)
    }
}

/// A lat-long probe's texels are taken as the average radiance over their footprint
/// (as `LatLongProbe::sphere_integral` takes them), so a cell's average is the texels'
/// values weighted by their exact overlap: the u overlap times the solid angle of the
/// θ overlap. Exact for that reading of the texels, at any pair of resolutions.
impl ProbeSource for LatLongProbe {
    fn native_rows(&self) -> Option<usize> {
        Some(self.height())
    }

    /// The texel the direction falls in (texel (row, col) covers u ∈ [col/w, (col+1)/w),
    /// v ∈ [row/h, (row+1)/h); v = 1 belongs to the last row).
    fn radiance_toward(&self, d_probe: [f64; 3]) -> [f64; 3] {
        let Some((u, v)) = vilcap_scene::probe::uv_from_direction(d_probe) else { return [0.0; 3] };
        let (w, h) = (self.width(), self.height());
        let col = ((u * w as f64).floor() as usize).min(w - 1);
        let row = ((v * h as f64).floor() as usize).min(h - 1);
        self.rgb()[row * w + col].map(f64::from)
    }

    fn cell_average(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> [f64; 3] {
        let (w, h) = (self.width(), self.height());
        let (mut acc, mut weight) = ([0.0; 3], 0.0);
        let col_lo = (u0 * w as f64).floor().max(0.0) as usize;
        let col_hi = ((u1 * w as f64).ceil() as usize).min(w);
        let row_lo = (v0 * h as f64).floor().max(0.0) as usize;
        let row_hi = ((v1 * h as f64).ceil() as usize).min(h);
        for row in row_lo..row_hi {
            let a = (row as f64 / h as f64).max(v0);
            let b = ((row + 1) as f64 / h as f64).min(v1);
            if !(b > a) {
                continue;
            }
            let theta = |v: f64| std::f64::consts::PI * v;
            // cos θa − cos θb without cancellation.
            let band = 2.0 * ((theta(a) + theta(b)) / 2.0).sin() * ((theta(b) - theta(a)) / 2.0).sin();
            for col in col_lo..col_hi {
                let du = ((col + 1) as f64 / w as f64).min(u1) - (col as f64 / w as f64).max(u0);
                if !(du > 0.0) {
                    continue;
                }
                let wgt = du * band;
                let t = self.rgb()[row * w + col];
                for c in 0..3 {
                    acc[c] += wgt * t[c] as f64;
                }
                weight += wgt;
            }
        }
        if weight > 0.0 {
            acc.map(|x| x / weight)
        } else {
            [0.0; 3]
        }
    }
}

/// An analytic probe as a source: each cell averaged by a 4 × 4 midpoint rule over
/// sub-cells (their exact solid angles, the radiance at each sub-cell's mean direction).
pub struct AnalyticSource<'a>(pub &'a (dyn AnalyticProbe + Sync));

impl ProbeSource for AnalyticSource<'_> {
    fn native_rows(&self) -> Option<usize> {
        None
    }

    fn radiance_toward(&self, d_probe: [f64; 3]) -> [f64; 3] {
        self.0.radiance(d_probe)
    }

    fn cell_average(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> [f64; 3] {
        const K: usize = 4;
        let (mut acc, mut weight) = ([0.0; 3], 0.0);
        for i in 0..K {
            for j in 0..K {
                let (a, b) = (u0 + (u1 - u0) * i as f64 / K as f64, u0 + (u1 - u0) * (i + 1) as f64 / K as f64);
                let (c, d) = (v0 + (v1 - v0) * j as f64 / K as f64, v0 + (v1 - v0) * (j + 1) as f64 / K as f64);
                let (m, omega_sr) = cell_direction_integral(a, b, c, d);
                let Some(dir) = crate::geometry::vec3::normalized(m) else { continue };
                let l = self.0.radiance(dir);
                for ch in 0..3 {
                    acc[ch] += omega_sr * l[ch];
                }
                weight += omega_sr;
            }
        }
        if weight > 0.0 {
            acc.map(|x| x / weight)
        } else {
            [0.0; 3]
        }
    }
}
