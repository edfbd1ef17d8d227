//! `mirror_reflection_error_px` and `mirror_flux_rel_error`: one lit projector pixel seen
//! in the chrome sphere. The prediction is independent of the renderer: the specular
//! point is solved in the plane through the camera centre C, the sphere centre O and
//! the source S (bisection on the angle φ from C's direction toward S's, where the
//! half vector of the unit directions to C and S is the normal), projected with the
//! camera; the spot's area in px² is the pixel's footprint area times |det ∂u/∂s| from
//! central differences of that solver along the panel's axes; its flux is
//! Fresnel(cos θ) × L × area. A Gaussian PSF (σ = 1 px) makes the centroid measurable
//! at sub-pixel precision.

use super::pose;
use crate::rig::error::RigError;
use crate::rig::prepared::PreparedRig;
use crate::rig::render::RigRenderOptions;
use crate::rig::scene::conductor_fresnel;
use crate::rig::vecm::{add_scaled, dot, normalized, sub, vector};
use crate::rig::world::{MirrorSphere, RigWorld};

pub const MIRROR_POSITION_BOUND_PX: f64 = 0.1;
pub const MIRROR_FLUX_BOUND_REL: f64 = 0.01;

#[derive(Debug, Clone, PartialEq)]
pub struct MirrorCheck {
    pub mirror_reflection_error_px: f64,
    pub mirror_flux_rel_error: f64,
    /// √(spot area): how small the lit pixel's image is, camera px.
    pub spot_size_px: f64,
    pub predicted_px: [f64; 2],
    pub measured_px: [f64; 2],
}

/// The specular point on sphere (centre `o`, radius `r`) between eye `c` and source `s`.
pub fn specular_point(c: [f64; 3], o: [f64; 3], r: f64, s: [f64; 3]) -> Option<[f64; 3]> {
    let e1 = normalized(sub(c, o))?;
    let sd = sub(s, o);
    let e2 = normalized(add_scaled(sd, e1, -dot(sd, e1)))?;
    let phi_s = dot(sd, e2).atan2(dot(sd, e1));
    let g = |phi: f64| {
        let (sn, cs) = phi.sin_cos();
        let n = add_scaled(e1.map(|v| v * cs), e2, sn);
        let x = add_scaled(o, n, r);
        let (uc, us) = (normalized(sub(c, x)).unwrap_or(n), normalized(sub(s, x)).unwrap_or(n));
        let t = add_scaled(e1.map(|v| -v * sn), e2, cs);
        (dot(uc, t) + dot(us, t), x)
    };
    let (mut lo, mut hi) = (0.0, phi_s);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid).0 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(g(0.5 * (lo + hi)).1)
}

pub fn mirror_reflection_check() -> Result<MirrorCheck, RigError> {
    let mut world = RigWorld::bare();
    world.object = None;
    let sphere = MirrorSphere::chrome([0.0, 0.0, 0.0], 0.025);
    world.mirror_sphere = Some(sphere.clone());
    let mut cam = RigWorld::default_camera("mirror", 112, 84, 2.0 * (42.0f64 / 1500.0).atan(), [0.35, 0.92, -0.25])?;
    cam.body = None;
    world.cameras = vec![cam];
    let rig = PreparedRig::new(world)?;
    let (lx, ly) = (600u32, 330u32);
    let fp = *rig.footprints().at(lx, ly).ok_or_else(|| crate::rig::error::invalid("lit pixel", (lx, ly), "misses the screen"))?;
    let l = [40.0, 40.0, 40.0];
    let mut radiance = vec![[0.0; 3]; rig.footprints().pixels.len()];
    radiance[(ly * rig.footprints().width_px + lx) as usize] = l;
    let screen = rig.intended_radiance(radiance)?;
    let options = RigRenderOptions { psf_sigma_px: Some(1.0), mirror_cells_per_axis: 4, ..RigRenderOptions::default() };
    let image = rig.render(0, &pose(0.0, 0.0, [0.0; 3]), &screen, &options)?;

    // Independent prediction.
    let cam = &rig.world().cameras[0].pinhole;
    let c = cam.centre_m();
    let uv_of = |s: [f64; 3]| specular_point(c, sphere.centre_m, sphere.radius_m, s).and_then(|x| cam.project(x));
    let no_point = || crate::rig::error::invalid("specular point", fp.centre_m, "has no solution or projection");
    let x = specular_point(c, sphere.centre_m, sphere.radius_m, fp.centre_m).ok_or_else(no_point)?;
    let predicted = cam.project(x).ok_or_else(no_point)?;
    let n = normalized(sub(x, sphere.centre_m)).ok_or_else(no_point)?;
    let cos_i = dot(normalized(sub(c, x)).ok_or_else(no_point)?, n);
    let panel = &rig.world().screen.panels[fp.panel as usize];
    let (ax, ay) = (vector(&panel.world_from_panel, [1.0, 0.0, 0.0]), vector(&panel.world_from_panel, [0.0, 1.0, 0.0]));
    let h = 1e-4;
    let d = |axis: [f64; 3]| -> Option<[f64; 2]> {
        let (p, m) = (uv_of(add_scaled(fp.centre_m, axis, h))?, uv_of(add_scaled(fp.centre_m, axis, -h))?);
        Some([(p[0] - m[0]) / (2.0 * h), (p[1] - m[1]) / (2.0 * h)])
    };
    let (jx, jy) = (d(ax).ok_or_else(no_point)?, d(ay).ok_or_else(no_point)?);
    let spot_area_px2 = (jx[0] * jy[1] - jx[1] * jy[0]).abs() * fp.area_m2;
    let predicted_flux = conductor_fresnel(cos_i, sphere.eta[1], sphere.kappa[1]) * l[1] * spot_area_px2;

    // Measured: centroid and sum over a window of ±8 px (8σ).
    let (mut sum, mut mx, mut my) = (0.0, 0.0, 0.0);
    let (cx, cy) = (predicted[0].round() as i64, predicted[1].round() as i64);
    for yy in cy - 8..=cy + 8 {
        for xx in cx - 8..=cx + 8 {
            if xx < 0 || yy < 0 || xx >= image.width_px as i64 || yy >= image.height_px as i64 {
                continue;
            }
            let v = image.radiance_rel[(yy * image.width_px as i64 + xx) as usize][1];
            sum += v;
            mx += v * xx as f64;
            my += v * yy as f64;
        }
    }
    let measured = if sum > 0.0 { [mx / sum, my / sum] } else { [f64::NAN; 2] };
    let err = ((measured[0] - predicted[0]).powi(2) + (measured[1] - predicted[1]).powi(2)).sqrt();
    Ok(MirrorCheck {
        mirror_reflection_error_px: if err.is_finite() { err } else { f64::INFINITY },
        mirror_flux_rel_error: (sum - predicted_flux).abs() / predicted_flux,
        spot_size_px: spot_area_px2.sqrt(),
        predicted_px: predicted,
        measured_px: measured,
    })
}
