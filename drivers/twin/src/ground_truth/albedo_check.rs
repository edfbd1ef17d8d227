//! The [max_albedo] figure: the largest directional albedo of the project's material
//! over a grid of materials and view angles, by the scene crate's own quadrature. The
//! BRDF's coupling makes a white material's albedo exactly 1 but for the lobe table's
//! error, so the bound is 1 + 1e-3.

use vilcap_scene::material::{directional_albedo, Material};

/// Quadrature budget per direction for [`max_albedo_check`].
const SAMPLES: usize = 8192;

/// (max albedo over the grid and channels, max quadrature-error estimate).
pub fn max_albedo_check() -> (f64, f64) {
    max_albedo_check_with(SAMPLES)
}

/// Grid: ρ ∈ {1, 0.5} (white is the worst case), F0 ∈ {0, 0.04, 0.5, 1} (per channel
/// at once, varied across channels), α from 0.01 to 1, μo from grazing (0.02) to 1.
pub fn max_albedo_check_with(samples: usize) -> (f64, f64) {
    let (mut max_albedo, mut max_error) = (0.0f64, 0.0f64);
    for rho in [1.0, 0.5] {
        for f0 in [[0.0, 0.0, 0.0], [0.04, 0.04, 0.04], [0.5, 0.04, 1.0], [1.0, 1.0, 1.0]] {
            for alpha in [0.01, 0.05, 0.2, 0.5, 1.0] {
                // The parameters are all in range: a failure would be a bug upstream,
                // reported as an infinite albedo rather than a panic.
                let Ok(m) = Material::new([rho; 3], f0, alpha) else { return (f64::INFINITY, f64::INFINITY) };
                for mu in [0.02f64, 0.1, 0.3, 0.6, 0.9, 1.0] {
                    let wo = [(1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu];
                    let a = directional_albedo(&m, wo, samples);
                    for c in 0..3 {
                        max_albedo = max_albedo.max(a.albedo[c]);
                        max_error = max_error.max(a.error[c]);
                    }
                }
            }
        }
    }
    (max_albedo, max_error)
}
