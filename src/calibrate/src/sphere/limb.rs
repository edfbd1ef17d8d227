//! The sphere's pose from its outline. The limb is where camera rays graze the
//! sphere: a cone around the direction `u` to the centre with half-angle `α`,
//! `sin α = R / |c|`. So the outline's rays `d_i` satisfy `d_i · u = cos α`, linear in
//! `w = u / cos α` (`d_i · w = 1`): a closed-form start, refined by Gauss–Newton on the
//! angular residuals `∠(d_i, u) − α` (the measured quantity). With the radius `R`
//! known the distance follows, `|c| = R / sin α`; a radius off by ε puts the centre ε
//! further along the same ray (the normals at each image point are unchanged, the hit
//! points move — image-formation.md, "Where the seed is wrong or loose", §5.2.2).
//!
//! **The outline.** The limb image shows the sphere against a backdrop of another
//! brightness (room light on the sphere, a dark cloth behind; either may be the brighter).
//! The disc is the largest connected region on the sphere's side of the mid level;
//! along rays from its centroid the profile is sampled (bilinear) and the edge taken
//! where it crosses half-way between its own inside and outside levels, each read
//! 2–3.5 px from the profile's steepest step: for a blur symmetric about the edge (lens
//! PSF, pixel area) that crossing is the edge itself, and levels read close to it are
//! not moved by a sphere that brightens toward its rim (a conductor's Fresnel).

use super::blobs::MonoImage;
use super::ray_camera;
use crate::error::CalibrateError;
use nalgebra::{Isometry3, Point3, Vector3};
use vilcap_scene::calibration::CameraIntrinsics;

/// How the outline is measured and which part of the disc is kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbConfig {
    /// Radial profiles taken around the outline.
    pub profiles: usize,
    /// Half-length of each profile around the first radius estimate, px.
    pub profile_half_length_px: f64,
    /// The rim rule (same as `SphereRayConfig::max_incidence_rad`): disc pixels whose
    /// incidence on the fitted sphere exceeds it count as masked.
    pub max_incidence_rad: f64,
}

impl Default for LimbConfig {
    fn default() -> Self {
        LimbConfig { profiles: 1440, profile_half_length_px: 8.0, max_incidence_rad: super::DEFAULT_MAX_INCIDENCE_RAD }
    }
}

/// The sphere found from its outline.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereLimbFit {
    pub centre_camera_m: Point3<f64>,
    pub centre_world_m: Point3<f64>,
    pub radius_m: f64,
    /// The cone's half-angle.
    pub limb_half_angle_rad: f64,
    /// Outline points used (camera px) and dropped as outliers.
    pub limb_points_used: usize,
    pub limb_points_dropped: usize,
    /// RMS of the angular residuals ∠(d_i, u) − α over the points used.
    pub residual_rms_rad: f64,
    /// Pixels of the segmented disc, and the share of them whose ray meets the fitted
    /// sphere at an incidence within the rim rule.
    pub disc_pixels: usize,
    pub unmasked_share: f64,
}

fn percentile(values: &[f32], q: f64) -> f64 {
    let mut v: Vec<f32> = values.iter().step_by((values.len() / 100_000).max(1)).copied().collect();
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    v.select_nth_unstable_by(k, f32::total_cmp);
    f64::from(v[k])
}

/// The largest 4-connected region where `inside(value)`; `None` if there is none.
fn largest_region(image: &MonoImage, inside: impl Fn(f32) -> bool) -> Option<Vec<usize>> {
    let (w, h) = (image.width_px as usize, image.height_px as usize);
    let mut label = vec![false; w * h];
    let mut best: Option<Vec<usize>> = None;
    for start in 0..w * h {
        if label[start] || !inside(image.pixels[start]) {
            continue;
        }
        label[start] = true;
        let mut region = vec![start];
        let mut k = 0;
        while k < region.len() {
            let i = region[k];
            k += 1;
            let (x, y) = (i % w, i / w);
            let mut push = |j: usize| {
                if !label[j] && inside(image.pixels[j]) {
                    label[j] = true;
                    region.push(j);
                }
            };
            if x > 0 {
                push(i - 1);
            }
            if x + 1 < w {
                push(i + 1);
            }
            if y > 0 {
                push(i - w);
            }
            if y + 1 < h {
                push(i + w);
            }
        }
        if best.as_ref().is_none_or(|b| region.len() > b.len()) {
            best = Some(region);
        }
    }
    best
}

/// Sub-pixel outline points (camera px) of the disc in `image`, with the disc's pixels.
pub fn limb_points(image: &MonoImage, config: &LimbConfig) -> Result<(Vec<[f64; 2]>, Vec<usize>), CalibrateError> {
    image.check()?;
    if config.profiles < 8 || !(config.profile_half_length_px >= 2.0) {
        return Err(CalibrateError::invalid("limb config", "at least 8 profiles of half-length ≥ 2 px"));
    }
    let (w, h) = (image.width_px as usize, image.height_px as usize);
    let (lo, hi) = (percentile(&image.pixels, 0.02), percentile(&image.pixels, 0.98));
    if !(hi > lo) {
        return Err(CalibrateError::DegenerateGeometry { reason: "the limb image is flat: no outline to fit".into() });
    }
    let mid = 0.5 * (lo + hi);
    // The sphere is the region that does not touch the border (the backdrop does).
    let bright = largest_region(image, |v| f64::from(v) > mid).unwrap_or_default();
    let dark = largest_region(image, |v| f64::from(v) <= mid).unwrap_or_default();
    let touches = |r: &[usize]| r.iter().any(|&i| i % w == 0 || i / w == 0 || i % w == w - 1 || i / w == h - 1);
    let disc = match (touches(&bright), touches(&dark)) {
        (false, _) if !bright.is_empty() => bright,
        (true, false) if !dark.is_empty() => dark,
        _ => return Err(CalibrateError::DegenerateGeometry { reason: "no disc wholly inside the limb image (the sphere must be seen whole, against a backdrop)".into() }),
    };
    let n = disc.len() as f64;
    if n < 50.0 {
        return Err(CalibrateError::DegenerateGeometry { reason: format!("the disc is {n} px: too small to fit an outline") });
    }
    let (cx, cy) = (disc.iter().map(|i| (i % w) as f64).sum::<f64>() / n, disc.iter().map(|i| (i / w) as f64).sum::<f64>() / n);
    let r0 = (n / std::f64::consts::PI).sqrt();
    let half = config.profile_half_length_px;
    let step = 0.25;
    let samples = (2.0 * half / step).round() as usize + 1;
    let mut points = Vec::with_capacity(config.profiles);
    for k in 0..config.profiles {
        let phi = std::f64::consts::TAU * k as f64 / config.profiles as f64;
        let (dx, dy) = (phi.cos(), phi.sin());
        let profile: Option<Vec<f64>> = (0..samples).map(|s| image.bilinear(cx + (r0 - half + s as f64 * step) * dx, cy + (r0 - half + s as f64 * step) * dy)).collect();
        let Some(profile) = profile else { continue };
        // The edge's first place: the steepest step of the profile; the levels on
        // either side from just beyond the blur (2–3.5 px), so that a sphere whose
        // brightness changes toward its rim (Fresnel) does not move the half level.
        let grad: Vec<f64> = (1..samples - 1).map(|i| (profile[i + 1] - profile[i - 1]).abs()).collect();
        let Some((g, _)) = grad.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else { continue };
        let edge = g + 1;
        let (near, far) = ((2.0 / step) as usize, (3.5 / step) as usize);
        if edge < far || edge + far >= samples {
            continue;
        }
        let mean = |r: std::ops::RangeInclusive<usize>| {
            let n = r.clone().count() as f64;
            r.map(|i| profile[i]).sum::<f64>() / n
        };
        let (inner, outer) = (mean(edge - far..=edge - near), mean(edge + near..=edge + far));
        if !((inner - outer).abs() > 0.25 * (hi - lo)) {
            continue;
        }
        let level = 0.5 * (inner + outer);
        let side = |v: f64| (v - level) * (inner - outer).signum() > 0.0;
        // The crossing nearest the steepest step.
        let Some(i) = (edge - near..edge + near).find(|&i| side(profile[i]) && !side(profile[i + 1])) else { continue };
        let t = (profile[i] - level) / (profile[i] - profile[i + 1]);
        let r = r0 - half + (i as f64 + t) * step;
        points.push([image.origin_px[0] + cx + r * dx, image.origin_px[1] + cy + r * dy]);
    }
    Ok((points, disc))
}

/// The cone through unit rays `d`: (u, α, residuals). Gauss–Newton from the linear
/// solution of `d_i · w = 1`.
fn fit_cone(d: &[Vector3<f64>]) -> Result<(Vector3<f64>, f64), CalibrateError> {
    let degenerate = || CalibrateError::DegenerateGeometry { reason: "the outline's rays do not determine a cone (too few, or along one line)".into() };
    if d.len() < 6 {
        return Err(degenerate());
    }
    let a = d.iter().fold(nalgebra::Matrix3::zeros(), |m, v| m + v * v.transpose());
    let b = d.iter().fold(Vector3::zeros(), |s, v| s + v);
    let w = a.lu().solve(&b).ok_or_else(degenerate)?;
    if !(w.norm() > 1.0) {
        return Err(degenerate());
    }
    let mut u = w.normalize();
    let mut alpha = (1.0 / w.norm()).acos();
    for _ in 0..8 {
        let e1 = u.cross(&if u.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
        let e2 = u.cross(&e1);
        let res = |p: &[f64; 3]| -> Vec<f64> {
            let uu = (u + e1 * p[0] + e2 * p[1]).normalize();
            d.iter().map(|v| v.dot(&uu).clamp(-1.0, 1.0).acos() - (alpha + p[2])).collect()
        };
        let r0 = res(&[0.0; 3]);
        let hstep = 1e-7;
        let cols: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                let mut p = [0.0; 3];
                p[k] = hstep;
                res(&p).iter().zip(&r0).map(|(a, b)| (a - b) / hstep).collect()
            })
            .collect();
        let mut jtj = nalgebra::Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for i in 0..d.len() {
            let j = Vector3::new(cols[0][i], cols[1][i], cols[2][i]);
            jtj += j * j.transpose();
            jtr += j * r0[i];
        }
        let dp = jtj.lu().solve(&(-jtr)).ok_or_else(degenerate)?;
        u = (u + e1 * dp[0] + e2 * dp[1]).normalize();
        alpha += dp[2];
        if dp.norm() < 1e-13 {
            break;
        }
    }
    if !(alpha > 0.0 && alpha < std::f64::consts::FRAC_PI_2) {
        return Err(degenerate());
    }
    Ok((u, alpha))
}

/// The sphere of known `radius_m` from its outline in `image` (camera `intrinsics`,
/// whose `camera_from_world` places it in `W`). Outline points off the cone by more
/// than 4 robust σ are dropped and the cone refitted once.
pub fn fit_sphere_limb(image: &MonoImage, intrinsics: &CameraIntrinsics, radius_m: f64, config: &LimbConfig) -> Result<SphereLimbFit, CalibrateError> {
    if !(radius_m.is_finite() && radius_m > 0.0) {
        return Err(CalibrateError::invalid("radius_m", format!("{radius_m} is not a positive length")));
    }
    let (points, disc) = limb_points(image, config)?;
    let rays: Vec<Vector3<f64>> = points.iter().map(|p| ray_camera(intrinsics, *p)).collect::<Result<_, _>>()?;
    let (mut u, mut alpha) = fit_cone(&rays)?;
    let resid = |u: &Vector3<f64>, a: f64, v: &Vector3<f64>| v.dot(u).clamp(-1.0, 1.0).acos() - a;
    let mut abs: Vec<f64> = rays.iter().map(|v| resid(&u, alpha, v).abs()).collect();
    abs.sort_by(f64::total_cmp);
    let cut = 4.0 * 1.4826 * abs[abs.len() / 2];
    let kept: Vec<Vector3<f64>> = rays.iter().copied().filter(|v| resid(&u, alpha, v).abs() <= cut.max(1e-12)).collect();
    let dropped = rays.len() - kept.len();
    if dropped > 0 {
        (u, alpha) = fit_cone(&kept)?;
    }
    let rms = (kept.iter().map(|v| resid(&u, alpha, v).powi(2)).sum::<f64>() / kept.len() as f64).sqrt();
    let centre_camera_m = Point3::from(u * (radius_m / alpha.sin()));
    let world_from_camera: Isometry3<f64> = intrinsics.camera_from_world().inverse();
    // The rim rule over the segmented disc.
    let w = image.width_px as usize;
    let mut kept_px = 0usize;
    let cos_max = config.max_incidence_rad.cos();
    for &i in &disc {
        let p = [image.origin_px[0] + (i % w) as f64, image.origin_px[1] + (i / w) as f64];
        let d = ray_camera(intrinsics, p)?;
        if let Some((_, n)) = super::reflect::hit_sphere(&Point3::origin(), &d, &centre_camera_m, radius_m) {
            if -d.dot(&n) >= cos_max {
                kept_px += 1;
            }
        }
    }
    Ok(SphereLimbFit {
        centre_camera_m,
        centre_world_m: world_from_camera * centre_camera_m,
        radius_m,
        limb_half_angle_rad: alpha,
        limb_points_used: kept.len(),
        limb_points_dropped: dropped,
        residual_rms_rad: rms,
        disc_pixels: disc.len(),
        unmasked_share: kept_px as f64 / disc.len() as f64,
    })
}
