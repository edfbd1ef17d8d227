//! Analytic probes with exact integrals, for tests and the twin's furnace test.
//!
//! - [`UniformProbe`]: L(d) = L everywhere. ∫ L dω = 4π L; irradiance E(n) = π L.
//! - [`CosineProbe`]: L(d) = a + b (up·d) = a + b cos θ, θ from the probe's up axis
//!   (+z unless stated). Radiance is non-negative only if a ≥ |b|, so that is required.
//!   ∫ L dω = 4π a (the cos θ term integrates to 0).
//!   E(n) = ∫_{n·d>0} (a + b up·d)(n·d) dω = π a + (2π/3) b (n·up):
//!   write up = (n·up) n + t with t ⟂ n; the t part is odd about n and vanishes over the
//!   hemisphere, and ∫_H (n·d)² dω = 2π ∫₀¹ μ² dμ = 2π/3, ∫_H (n·d) dω = π.
//!   At n = up that is π a + 2π b/3; at n = −up, π a − 2π b/3.

use std::f64::consts::PI;

use super::error::{ProbeError, ProbeResult};
use super::latlong::LatLongProbe;

/// A probe given by a formula, with its exact integrals.
pub trait AnalyticProbe {
    /// Radiance toward unit direction `d` (probe frame).
    fn radiance(&self, d: [f64; 3]) -> [f64; 3];
    /// ∫ L dω over the sphere.
    fn sphere_integral(&self) -> [f64; 3];
    /// Irradiance on a surface with unit normal `n` (probe frame).
    fn irradiance(&self, n: [f64; 3]) -> [f64; 3];

    /// Sampled at texel centres into a `width × height` lat-long probe.
    fn to_latlong(&self, width: usize, height: usize) -> ProbeResult<LatLongProbe> {
        LatLongProbe::from_fn(width, height, |d| self.radiance(d))
    }
}

fn finite_non_negative(name: &str, v: [f64; 3]) -> ProbeResult<()> {
    if v.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Ok(())
    } else {
        Err(ProbeError::InvalidParameter(format!("{name} = {v:?}: must be finite and ≥ 0")))
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformProbe {
    radiance: [f64; 3],
}

impl UniformProbe {
    pub fn new(radiance: [f64; 3]) -> ProbeResult<Self> {
        finite_non_negative("radiance", radiance)?;
        Ok(UniformProbe { radiance })
    }
}

impl AnalyticProbe for UniformProbe {
    fn radiance(&self, _d: [f64; 3]) -> [f64; 3] {
        self.radiance
    }
    fn sphere_integral(&self) -> [f64; 3] {
        self.radiance.map(|l| 4.0 * PI * l)
    }
    fn irradiance(&self, _n: [f64; 3]) -> [f64; 3] {
        self.radiance.map(|l| PI * l)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CosineProbe {
    a: [f64; 3],
    b: [f64; 3],
    up: [f64; 3],
}

impl CosineProbe {
    /// L = a + b cos θ about the probe's +z.
    pub fn new(a: [f64; 3], b: [f64; 3]) -> ProbeResult<Self> {
        Self::with_up(a, b, [0.0, 0.0, 1.0])
    }

    /// L = a + b (up·d) about any axis `up` (normalised here).
    pub fn with_up(a: [f64; 3], b: [f64; 3], up: [f64; 3]) -> ProbeResult<Self> {
        finite_non_negative("a", a)?;
        if !b.iter().all(|x| x.is_finite()) {
            return Err(ProbeError::InvalidParameter(format!("b = {b:?} is not finite")));
        }
        if (0..3).any(|c| a[c] < b[c].abs()) {
            return Err(ProbeError::InvalidParameter(format!(
                "a = {a:?} < |b| = {:?} somewhere: radiance would be negative",
                b.map(f64::abs)
            )));
        }
        let len = (up[0] * up[0] + up[1] * up[1] + up[2] * up[2]).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            return Err(ProbeError::InvalidParameter(format!("up = {up:?} has no direction")));
        }
        Ok(CosineProbe { a, b, up: up.map(|x| x / len) })
    }

    fn cos_to_up(&self, d: [f64; 3]) -> f64 {
        self.up[0] * d[0] + self.up[1] * d[1] + self.up[2] * d[2]
    }
}

impl AnalyticProbe for CosineProbe {
    fn radiance(&self, d: [f64; 3]) -> [f64; 3] {
        let c = self.cos_to_up(d);
        [0, 1, 2].map(|ch| self.a[ch] + self.b[ch] * c)
    }
    fn sphere_integral(&self) -> [f64; 3] {
        self.a.map(|a| 4.0 * PI * a)
    }
    fn irradiance(&self, n: [f64; 3]) -> [f64; 3] {
        let c = self.cos_to_up(n);
        [0, 1, 2].map(|ch| PI * self.a[ch] + 2.0 * PI / 3.0 * self.b[ch] * c)
    }
}
