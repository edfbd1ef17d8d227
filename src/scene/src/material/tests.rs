//! Tests of the material module: the microfacet functions, reciprocity, the table, and
//! the energy bound on a grid of materials and angles.

use std::f64::consts::PI;

use super::spec_table::{specular_albedo_parts, SpecTable};
use super::*;

const N: [f64; 3] = [0.0, 0.0, 1.0];

fn dir(theta_rad: f64, phi_rad: f64) -> [f64; 3] {
    [theta_rad.sin() * phi_rad.cos(), theta_rad.sin() * phi_rad.sin(), theta_rad.cos()]
}

#[test]
fn ggx_d_integrates_to_one_over_projected_microfacet_area() {
    for alpha in [0.05, 0.1, 0.3, 0.8] {
        // 2π ∫₀^{π/2} D(cos θ) cos θ sin θ dθ, midpoint rule fine enough for α = 0.05.
        let n = 200_000;
        let step = PI / 2.0 / n as f64;
        let total: f64 = (0..n)
            .map(|i| {
                let t = (i as f64 + 0.5) * step;
                ggx_d(alpha, t.cos()) * t.cos() * t.sin()
            })
            .sum::<f64>()
            * 2.0
            * PI
            * step;
        assert!((total - 1.0).abs() < 1e-3, "alpha {alpha}: {total}");
    }
    assert_eq!(ggx_d(0.3, -0.2), 0.0, "no microfacets face away");
}

#[test]
fn smith_g2_is_in_unit_interval_and_one_at_normal_directions() {
    for alpha in [0.01, 0.05, 0.3, 1.0] {
        assert!((smith_g2(alpha, 1.0, 1.0) - 1.0).abs() < 1e-15);
        assert!((smith_g1(alpha, 1.0) - 1.0).abs() < 1e-15);
        for i in 0..=20 {
            for j in 0..=20 {
                let (mu_i, mu_o) = (i as f64 / 20.0, j as f64 / 20.0);
                let g2 = smith_g2(alpha, mu_i, mu_o);
                assert!((0.0..=1.0).contains(&g2), "G2({alpha}, {mu_i}, {mu_o}) = {g2}");
                // Height-correlated is at least the separable product.
                let sep = smith_g1(alpha, mu_i) * smith_g1(alpha, mu_o);
                assert!(g2 >= sep - 1e-15, "{g2} < {sep}");
            }
        }
        assert_eq!(smith_g2(alpha, 0.0, 0.5), 0.0, "grazing incidence is fully shadowed");
    }
    // Λ exact at θ = 60°, α = 0.5: (−1 + √(1 + 0.25·3)) / 2.
    let want = (-1.0 + 1.75f64.sqrt()) / 2.0;
    assert!((ggx_lambda(0.5, 0.5) - want).abs() < 1e-15);
}

#[test]
fn schlick_is_f0_at_normal_and_one_at_grazing() {
    for f0 in [0.0, 0.02, 0.04, 0.5, 1.0] {
        assert!((schlick_fresnel(f0, 1.0) - f0).abs() < 1e-15);
        assert!((schlick_fresnel(f0, 0.0) - 1.0).abs() < 1e-15);
        // Monotone in between for F0 < 1.
        assert!(schlick_fresnel(f0, 0.5) <= schlick_fresnel(f0, 0.2) + 1e-15);
    }
    assert_eq!(schlick_fresnel_rgb([0.1, 0.2, 0.3], 1.0), [0.1, 0.2, 0.3]);
    assert_eq!(alpha_from_perceptual_roughness(0.5), 0.25);
}

/// A deterministic stream of directions in the upper hemisphere.
fn directions(count: usize) -> Vec<[f64; 3]> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count).map(|_| dir((next() * 0.999).acos(), 2.0 * PI * next())).collect()
}

#[test]
fn brdf_is_reciprocal() {
    let dirs = directions(400);
    for alpha in [0.01, 0.05, 0.3, 1.0] {
        let m = Material::new([0.3, 0.6, 0.9], [0.04, 0.5, 1.0], alpha).expect("valid");
        for pair in dirs.chunks(2) {
            let (a, b) = (pair[0], pair[1]);
            let (f_ab, f_ba) = (m.eval(N, a, b), m.eval(N, b, a));
            for c in 0..3 {
                let tol = 1e-12 * f_ab[c].abs().max(1.0);
                assert!((f_ab[c] - f_ba[c]).abs() <= tol, "alpha {alpha}: {f_ab:?} vs {f_ba:?}");
            }
        }
    }
}

#[test]
fn brdf_is_zero_below_the_surface_and_for_bad_input() {
    let m = Material::new([0.5; 3], [0.04; 3], 0.3).expect("valid");
    let up = dir(0.3, 0.0);
    let below = [0.0, 0.0, -1.0];
    assert_eq!(m.eval(N, below, up), [0.0; 3]);
    assert_eq!(m.eval(N, up, below), [0.0; 3]);
    assert_eq!(m.eval(N, [f64::NAN, 0.0, 1.0], up), [0.0; 3]);
    assert!(m.eval(N, up, up).iter().all(|f| *f > 0.0));
}

#[test]
fn material_parameters_are_checked() {
    assert!(Material::new([0.5; 3], [0.04; 3], 0.0).is_err());
    assert!(Material::new([0.5; 3], [0.04; 3], 1.5).is_err());
    assert!(Material::new([1.2, 0.0, 0.0], [0.04; 3], 0.3).is_err());
    assert!(Material::new([f64::NAN; 3], [0.04; 3], 0.3).is_err());
    let err = Material::new([0.5; 3], [-0.1, 0.0, 0.0], 0.3).expect_err("negative f0");
    assert!(err.to_string().contains("f0"), "{err}");
    let json = r#"{"albedo":[0.5,0.5,0.5],"f0":[0.04,0.04,0.04],"alpha":0.3}"#;
    let m: Material = serde_json::from_str(json).expect("valid material json");
    assert_eq!(m.alpha(), 0.3);
    let bad = r#"{"albedo":[0.5,0.5,0.5],"f0":[0.04,0.04,0.04],"alpha":3.0}"#;
    assert!(serde_json::from_str::<Material>(bad).is_err());
    assert_eq!(serde_json::to_string(&m).expect("ser"), json);
}

#[test]
fn spec_table_matches_fine_quadrature() {
    // Off-node points in both μ and α, against a 4× finer direct rule.
    let table = SpecTable::get();
    let mut worst = 0.0f64;
    for alpha in [0.012, 0.05, 0.1, 0.23, 0.3, 0.55, 0.97] {
        for mu in [0.0005, 0.003, 0.0174, 0.05, 0.13, 0.31, 0.5, 0.77, 0.99] {
            let (a, b) = specular_albedo_parts(alpha, mu, 192);
            let (ta, tb) = table.parts(alpha, mu);
            worst = worst.max((a - ta).abs()).max((b - tb).abs()).max((a + b - ta - tb).abs());
        }
    }
    // Mostly the 64-point rule's own convergence (it errs low, which is the side that
    // can push a white material's albedo above 1, by this much at most).
    assert!(worst < 4e-4, "table error {worst}");
}

#[test]
fn directional_albedo_never_exceeds_one_on_the_material_grid() {
    let mut worst = f64::NEG_INFINITY;
    for albedo in [0.0, 0.5, 1.0] {
        for f0 in [0.02, 0.04, 1.0] {
            for alpha in [0.05, 0.1, 0.3, 1.0] {
                let m = Material::new([albedo; 3], [f0; 3], alpha).expect("valid");
                for theta_deg in 0..=89 {
                    let wo = dir((theta_deg as f64).to_radians(), 0.0);
                    let est = directional_albedo(&m, wo, 2 * 48 * 48);
                    let (a, err) = (est.albedo[0], est.error[0]);
                    worst = worst.max(a - 1.0);
                    assert!(
                        a <= 1.0 + 1e-3,
                        "albedo {albedo}, F0 {f0}, alpha {alpha}, theta {theta_deg} deg: \
                         A = {a} (quadrature error estimate {err})"
                    );
                    assert!(a >= 0.0);
                    if albedo == 1.0 {
                        // White: the coupling makes it a perfect furnace.
                        assert!(
                            (a - 1.0).abs() <= 1e-3 + err,
                            "white with F0 {f0}, alpha {alpha}, theta {theta_deg} deg: A = {a} \
                             (quadrature error estimate {err})"
                        );
                    }
                }
            }
        }
    }
    assert!(worst < 1e-3, "worst excess {worst}");
}

#[test]
fn white_lambertian_has_albedo_one() {
    // F0 = 0: Schlick's grazing term remains, and the coupling gives it its energy back.
    for alpha in [0.05, 0.3, 1.0] {
        let m = Material::new([1.0; 3], [0.0; 3], alpha).expect("valid");
        for theta_deg in [0.0, 30.0, 60.0, 85.0] {
            let est = directional_albedo(&m, dir(f64::to_radians(theta_deg), 1.0), 4096);
            let (a, err) = (est.albedo[1], est.error[1]);
            assert!((a - 1.0).abs() <= err + 2e-4, "alpha {alpha}, theta {theta_deg}: A = {a} ± {err}");
        }
    }
}

#[test]
fn diffuse_term_albedo_is_rho_times_one_minus_e() {
    // The coupling's claim, checked by a quadrature independent of the table: a
    // cosine-weighted midpoint rule over f_d alone.
    let m = Material::new([0.8, 0.5, 0.2], [0.04, 0.3, 1.0], 0.2).expect("valid");
    let wo = dir(1.0, 0.0);
    let n = 300;
    let mut total = [0.0; 3];
    for i in 0..n {
        for j in 0..n {
            let (u1, u2) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            let r = u1.sqrt();
            let wi = [r * (2.0 * PI * u2).cos(), r * (2.0 * PI * u2).sin(), (1.0 - u1).sqrt()];
            let f = m.eval_diffuse(N, wi, wo);
            for c in 0..3 {
                total[c] += f[c] * PI / (n * n) as f64;
            }
        }
    }
    let e = m.specular_albedo(wo[2]);
    for c in 0..3 {
        let want = m.albedo()[c] * (1.0 - e[c]);
        assert!((total[c] - want).abs() < 2e-4, "channel {c}: {} vs {want}", total[c]);
    }
}

#[test]
fn specular_albedo_from_eval_matches_table() {
    let m = Material::new([0.0; 3], [1.0, 0.04, 0.5], 0.3).expect("valid");
    for theta_deg in [0.0, 45.0, 80.0] {
        let wo = dir(f64::to_radians(theta_deg), 0.0);
        let est = directional_albedo(&m, wo, 8192);
        let e = m.specular_albedo(wo[2]);
        for c in 0..3 {
            assert!((est.albedo[c] - e[c]).abs() < 5e-4 + est.error[c], "theta {theta_deg} ch {c}: {est:?} vs {e:?}");
        }
        // A rough conductor loses energy to missing multiple scattering: E < 1.
        assert!(e[0] < 1.0 && e[0] > 0.8, "{e:?}");
    }
}

#[test]
fn directional_albedo_below_horizon_is_zero() {
    let m = Material::new([1.0; 3], [0.04; 3], 0.3).expect("valid");
    let est = directional_albedo(&m, [0.0, 0.0, -1.0], 512);
    assert_eq!(est.albedo, [0.0; 3]);
}

#[test]
fn smooth_texture_follows_its_formula() {
    let tex = SmoothTextureMaterial {
        albedo_a: [0.1, 0.2, 0.3],
        albedo_b: [0.9, 0.8, 0.7],
        alpha_a: 0.05,
        alpha_b: 0.8,
        f0: [0.04; 3],
        cycles_u: 2,
        cycles_v: 1,
    };
    tex.check().expect("valid texture");
    // u = 1/8, v = 1/4: sin(π/2)·sin(π/2) = 1 → t_ρ = 1; cos·cos = 0 → t_α = ½.
    let m = tex.material_at([0.125, 0.25]);
    assert!((m.albedo()[0] - 0.9).abs() < 1e-12, "{:?}", m.albedo());
    assert!((m.alpha() - (0.05f64 * 0.8).sqrt()).abs() < 1e-12, "{}", m.alpha());
    // At the origin t_ρ = ½ and t_α = 1.
    let m0 = tex.material_at([0.0, 0.0]);
    assert!((m0.albedo()[2] - 0.5).abs() < 1e-12 && (m0.alpha() - 0.8).abs() < 1e-12);
    // Periodic: seamless across UV edges.
    assert_eq!(tex.material_at([1.0, 1.0]).albedo().map(|x| (x * 1e9).round()), m0.albedo().map(|x| (x * 1e9).round()));
    assert_eq!(tex.material_at([f64::NAN, 0.3]), m0, "non-finite UV reads as (0, 0)");
    let bad = SmoothTextureMaterial { alpha_b: 2.0, ..tex };
    assert!(bad.check().is_err());
}

