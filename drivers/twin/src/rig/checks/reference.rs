//! `render_rel_error_vs_reference`: the fast path against the brute-force reference on
//! one pose, for a single lit pixel, a lit region and a whole probe (rig-ideal frames).
//! With the default options the single lit pixel takes the per-frame walk (a sparse
//! frame) and the region and the probe the pose's transport cache (transport.rs), so
//! both fast paths are measured; `ReferenceCase::transport` says which one ran.
//! Both use the same camera samples (pixel centres), so the figure measures the light
//! integral, not pixel aliasing. The relative error is ‖fast − ref‖₂ / ‖ref‖₂ over all
//! pixels and channels; the σ figure is the worst pixel's |fast − ref| in units of the
//! shot noise (plus 5 e read noise) at an exposure that puts the brightest reference
//! pixel at 80 % of a 10 000 e full well (SensorModel::reference()).

use std::sync::Arc;

use vilcap_scene::material::Material;
use vilcap_scene::mesh::builtin::uv_sphere;

use super::pose;
use crate::rig::error::RigError;
use crate::rig::prepared::PreparedRig;
use crate::rig::radiance::ScreenRadiance;
use crate::rig::render::RigRenderOptions;
use crate::rig::vecm::{dot, normalized};
use crate::rig::world::{RigObject, RigSurface, RigWorld};
use crate::sensor::SensorModel;

pub const REFERENCE_BOUND_REL: f64 = 0.005;
pub const REFERENCE_BOUND_SIGMA: f64 = 0.3;

#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceCase {
    pub name: &'static str,
    /// The fast render came from the pose's transport cache (else the per-frame walk).
    pub transport: bool,
    pub rel_error: f64,
    pub sigma_error: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceCheck {
    /// Worst of the cases.
    pub render_rel_error_vs_reference: f64,
    pub render_error_vs_reference_sigma: f64,
    pub cases: Vec<ReferenceCase>,
}

pub fn compare(fast: &[[f64; 3]], reference: &[[f64; 3]]) -> (f64, f64) {
    let sensor = SensorModel::reference();
    let peak = reference.iter().flatten().fold(0.0f64, |m, v| m.max(*v));
    let scale = if peak > 0.0 { 0.8 * sensor.full_well_electrons / peak } else { 0.0 };
    let (mut num, mut den, mut worst) = (0.0, 0.0, 0.0f64);
    for (f, r) in fast.iter().zip(reference) {
        for c in 0..3 {
            num += (f[c] - r[c]).powi(2);
            den += r[c] * r[c];
            let e = r[c] * scale;
            let sigma = (e + sensor.read_noise_electrons.powi(2)).sqrt();
            worst = worst.max((f[c] - r[c]).abs() * scale / sigma);
        }
    }
    ((num / den.max(f64::MIN_POSITIVE)).sqrt(), worst)
}

/// The check with the given fast-render options (threads, θ; camera samples are fixed).
pub fn render_vs_reference_check(options: &RigRenderOptions) -> Result<ReferenceCheck, RigError> {
    let material = Material::new([0.5, 0.4, 0.3], [0.04; 3], 0.2).map_err(|e| crate::rig::error::invalid("material", "", e.to_string()))?;
    let world = RigWorld {
        projector: RigWorld::default_projector(128, 96)?,
        cameras: vec![
            RigWorld::default_camera("ref", 32, 24, 0.1, [0.35, 0.92, -0.25])?,
            RigWorld::default_camera("other", 32, 24, 0.1, [-0.35, 0.92, 0.25])?,
        ],
        object: Some(RigObject { mesh: uv_sphere(0.04, 32, 16), surface: RigSurface::Material(Arc::new(material)), reference_point_board_m: [0.0; 3] }),
        ..RigWorld::default()
    };
    let rig = PreparedRig::new(world)?;
    let world_from_board = pose(0.2, 0.5, [0.004, 0.0, 0.008]);
    let (w, n) = (rig.footprints().width_px, rig.footprints().pixels.len());
    let mut single = vec![[0.0; 3]; n];
    single[(40 * w + 80) as usize] = [50.0, 50.0, 50.0];
    let region: Vec<[f64; 3]> = (0..n).map(|i| {
        let (x, y) = (i as u32 % w, i as u32 / w);
        if (20..60).contains(&x) && (16..40).contains(&y) { [1.0, 0.8, 0.6] } else { [0.0; 3] }
    }).collect();
    let sun = normalized([0.25, 1.0, 0.3]).unwrap_or([0.0, 1.0, 0.0]);
    let probe = move |d: [f64; 3]| {
        let sky = 0.3 * (1.2 + d[2]);
        let s = 20.0 * (-(1.0 - dot(d, sun)) / 0.002).exp();
        [sky + s, 0.9 * sky + s, 1.1 * sky + 0.8 * s]
    };
    let frames: Vec<(&'static str, ScreenRadiance)> = vec![
        ("single lit pixel", rig.intended_radiance(single)?),
        ("lit region", rig.intended_radiance(region)?),
        ("whole probe", rig.probe_radiance(&probe, &world_from_board)?),
    ];
    let options = RigRenderOptions { samples_per_axis: 1, jitter: false, psf_sigma_px: None, ..options.clone() };
    let cache = rig.prepare_pose(0, &world_from_board, &options)?;
    let mut cases = Vec::new();
    for (name, screen) in &frames {
        let fast = cache.render_frame(screen)?;
        let reference = cache.render_with(screen, crate::rig::render::ShadeMode::Reference { emitter_sub_samples: 1 })?;
        let (rel_error, sigma_error) = compare(&fast.radiance_rel, &reference.radiance_rel);
        cases.push(ReferenceCase { name, transport: cache.uses_transport(screen), rel_error, sigma_error });
    }
    Ok(ReferenceCheck {
        render_rel_error_vs_reference: cases.iter().map(|c| c.rel_error).fold(0.0, f64::max),
        render_error_vs_reference_sigma: cases.iter().map(|c| c.sigma_error).fold(0.0, f64::max),
        cases,
    })
}
