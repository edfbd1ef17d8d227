//! The solid angle of the part of a spherical cap (the sun's disc) inside a lat-long
//! texel, `{θ₀ ≤ θ ≤ θ₁, φ₀ ≤ φ ≤ φ₁}` in the angles of convention.rs.
//!
//! On the meridian half-plane at azimuth φ, a point at polar angle θ is in the cap of
//! radius α about (θ_s, φ_s) when d·s = A cos θ + B sin θ ≥ cos α, with A = cos θ_s,
//! B = sin θ_s cos(φ − φ_s). Writing A cos θ + B sin θ = R cos(θ − β) (R = √(A² + B²),
//! β = atan2(B, A)) gives the exact θ-interval [β − γ, β + γ], γ = acos(cos α / R),
//! repeated every 2π and cut to [θ₀, θ₁]. Its solid angle per unit φ is
//! cos θ_lo − cos θ_hi, which is integrated over φ by Gauss–Legendre after the
//! substitution φ = φ_s + Δ sin ψ (Δ the cap's azimuthal half-width), which takes away
//! the square-root edges of the cap so the rule converges fast; what remains are kinks
//! where the cap crosses θ₀ or θ₁, handled by many panels. The tests compare with
//! brute-force counting and with the cap's exact area 2π(1 − cos α).

use std::f64::consts::PI;

/// The cap: centre (polar angle, azimuth) and angular radius, radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cap {
    pub theta_rad: f64,
    pub phi_rad: f64,
    pub radius_rad: f64,
}

/// A texel-shaped region: θ ∈ [θ₀, θ₁] ⊂ [0, π], φ ∈ [φ₀, φ₁] (any real φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AngularBox {
    pub theta0_rad: f64,
    pub theta1_rad: f64,
    pub phi0_rad: f64,
    pub phi1_rad: f64,
}

const PANELS: usize = 24;
/// 8-point Gauss–Legendre nodes and weights on [−1, 1].
const GL_NODES: [f64; 8] = [
    -0.960_289_856_497_536_3,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_WEIGHTS: [f64; 8] = [
    0.101_228_536_290_376_26,
    0.222_381_034_453_374_47,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_47,
    0.101_228_536_290_376_26,
];

impl Cap {
    /// The θ range the cap touches, for skipping rows that cannot overlap.
    pub(crate) fn theta_range_rad(&self) -> (f64, f64) {
        ((self.theta_rad - self.radius_rad).max(0.0), (self.theta_rad + self.radius_rad).min(PI))
    }

    /// The cap's azimuthal half-width Δ; `None` when it contains a pole (all φ).
    fn phi_half_width_rad(&self) -> Option<f64> {
        if self.theta_rad <= self.radius_rad || self.theta_rad >= PI - self.radius_rad {
            None
        } else {
            Some((self.radius_rad.sin() / self.theta_rad.sin()).min(1.0).asin())
        }
    }

    /// cos θ_lo − cos θ_hi of the cap's part of the meridian at φ, within [θ₀, θ₁].
    fn meridian_measure(&self, phi_rad: f64, theta0_rad: f64, theta1_rad: f64) -> f64 {
        let a = self.theta_rad.cos();
        let b = self.theta_rad.sin() * (phi_rad - self.phi_rad).cos();
        let r = (a * a + b * b).sqrt();
        let cos_radius = self.radius_rad.cos();
        if r <= cos_radius {
            return 0.0;
        }
        let gamma = (cos_radius / r).min(1.0).acos();
        let beta = b.atan2(a);
        let mut measure = 0.0;
        for shift in [-2.0 * PI, 0.0, 2.0 * PI] {
            let lo = theta0_rad.max(beta - gamma + shift);
            let hi = theta1_rad.min(beta + gamma + shift);
            if hi > lo {
                measure += lo.cos() - hi.cos();
            }
        }
        measure
    }

    /// Solid angle (sr) of the cap inside `region`.
    pub(crate) fn overlap_sr(&self, region: &AngularBox) -> f64 {
        let (cap_lo, cap_hi) = self.theta_range_rad();
        if region.theta1_rad <= cap_lo || region.theta0_rad >= cap_hi || region.phi1_rad <= region.phi0_rad {
            return 0.0;
        }
        let measure = |phi: f64| self.meridian_measure(phi, region.theta0_rad, region.theta1_rad);
        match self.phi_half_width_rad() {
            None => gauss_legendre(region.phi0_rad, region.phi1_rad, measure),
            Some(half_rad) => {
                let mut total = 0.0;
                // The texel's φ range may meet the cap's one turn either way.
                for turn in [-2.0 * PI, 0.0, 2.0 * PI] {
                    let centre = self.phi_rad + turn;
                    let lo = region.phi0_rad.max(centre - half_rad);
                    let hi = region.phi1_rad.min(centre + half_rad);
                    if hi <= lo {
                        continue;
                    }
                    // φ = centre + Δ sin ψ, dφ = Δ cos ψ dψ.
                    let psi = |phi: f64| ((phi - centre) / half_rad).clamp(-1.0, 1.0).asin();
                    total += gauss_legendre(psi(lo), psi(hi), |p| {
                        half_rad * p.cos() * measure(centre + half_rad * p.sin())
                    });
                }
                total
            }
        }
    }
}

fn gauss_legendre(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let panel = (b - a) / PANELS as f64;
    let mut total = 0.0;
    for k in 0..PANELS {
        let mid = a + panel * (k as f64 + 0.5);
        for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS) {
            total += w * f(mid + 0.5 * panel * x);
        }
    }
    0.5 * panel * total
}

#[cfg(test)]
mod tests {
    use super::*;

    fn whole_sphere() -> AngularBox {
        AngularBox { theta0_rad: 0.0, theta1_rad: PI, phi0_rad: -PI, phi1_rad: PI }
    }

    fn cap_area(radius_rad: f64) -> f64 {
        2.0 * PI * (1.0 - radius_rad.cos())
    }

    #[test]
    fn the_whole_cap_has_its_exact_area_anywhere() {
        for (theta, phi) in [(1.0, 0.3), (0.001, 2.0), (PI - 0.002, -1.0), (PI / 2.0, PI - 0.001), (0.02, 0.0)] {
            for radius in [0.004_625, 0.05, 0.3] {
                let cap = Cap { theta_rad: theta, phi_rad: phi, radius_rad: radius };
                let got = cap.overlap_sr(&whole_sphere());
                let want = cap_area(radius);
                assert!((got / want - 1.0).abs() < 1e-9, "θ {theta} φ {phi} α {radius}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn pieces_of_a_grid_add_up_to_the_cap() {
        // Cut the sphere into a coarse lat-long grid that slices the cap several ways,
        // including across the −x seam (φ = ±π).
        let cap = Cap { theta_rad: 1.2, phi_rad: PI - 0.01, radius_rad: 0.05 };
        let (w, h) = (400, 200);
        let mut total = 0.0;
        for row in 0..h {
            for col in 0..w {
                total += cap.overlap_sr(&AngularBox {
                    theta0_rad: PI * row as f64 / h as f64,
                    theta1_rad: PI * (row + 1) as f64 / h as f64,
                    phi0_rad: 2.0 * PI * col as f64 / w as f64 - PI,
                    phi1_rad: 2.0 * PI * (col + 1) as f64 / w as f64 - PI,
                });
            }
        }
        let want = cap_area(0.05);
        assert!((total / want - 1.0).abs() < 1e-6, "{total} vs {want}");
    }

    #[test]
    fn a_partial_texel_matches_brute_force_counting() {
        let cap = Cap { theta_rad: 0.8, phi_rad: 0.4, radius_rad: 0.1 };
        // A box that cuts the cap through its middle in θ and off-centre in φ.
        let region = AngularBox { theta0_rad: 0.8, theta1_rad: 1.0, phi0_rad: 0.43, phi1_rad: 0.7 };
        let s = [cap.theta_rad.sin() * cap.phi_rad.cos(), cap.theta_rad.sin() * cap.phi_rad.sin(), cap.theta_rad.cos()];
        let n = 1500;
        let (mu0, mu1) = (region.theta0_rad.cos(), region.theta1_rad.cos());
        let mut inside = 0usize;
        for i in 0..n {
            let mu = mu0 + (mu1 - mu0) * (i as f64 + 0.5) / n as f64;
            let sin_t = (1.0 - mu * mu).sqrt();
            for j in 0..n {
                let phi = region.phi0_rad + (region.phi1_rad - region.phi0_rad) * (j as f64 + 0.5) / n as f64;
                let d = [sin_t * phi.cos(), sin_t * phi.sin(), mu];
                if d[0] * s[0] + d[1] * s[1] + d[2] * s[2] >= cap.radius_rad.cos() {
                    inside += 1;
                }
            }
        }
        let area = (mu0 - mu1) * (region.phi1_rad - region.phi0_rad);
        let brute = area * inside as f64 / (n * n) as f64;
        let got = cap.overlap_sr(&region);
        assert!((got / brute - 1.0).abs() < 2e-3, "{got} vs brute force {brute}");
    }
}
