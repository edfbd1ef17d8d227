//! The furnace figure: a white Lambertian sphere under (a) a uniform probe and (b) a
//! tilted `CosineProbe` a + b (up·d), each written to an EXR file and read back through
//! `read_probe_exr` (so the file path, the lat-long convention and R_env are all in the
//! loop), rendered by `render_ground_truth`, against the exact answer per pixel
//!
//! ```text
//! L_o = (ρ/π) · E(R_env n),   E from the probe's exact `irradiance`,
//! ```
//!
//! n the shading normal the camera ray hits (a convex sphere does not shadow itself;
//! terminator.rs keeps its tessellation from doing so). The figure is the MAX relative
//! error over object pixels and channels. Pure Lambertian (`Surface::Lambertian`): the
//! project's material at F0 = 0 keeps a Schlick lobe and is not ρ/π (options.rs).
//!
//! The cosine probe's axis is tilted off +z on purpose: about +z, a spin of R_env would
//! change nothing, and a furnace that cannot see R_env cannot fail on it.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use vilcap_scene::mesh::builtin::uv_sphere;
use vilcap_scene::probe::{read_probe_exr, write_probe_exr, AnalyticProbe, CosineProbe, EnvRotation, ExrPrecision, LatLongProbe, UniformProbe};

use super::error::GroundTruthError;
use super::options::{RenderMode, RenderOptions, Surface};
use super::render::render_ground_truth_with_bvh;
use crate::geometry::{Bvh, Camera};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FurnaceCheck {
    /// Max relative error over object pixels and channels, uniform probe.
    pub uniform_rel_error: f64,
    /// The same under the cosine probe.
    pub cosine_rel_error: f64,
    /// The larger of the two.
    pub max_rel_error: f64,
    /// Object pixels compared (per probe).
    pub object_pixels: usize,
}

/// What the furnace renders with. `render_env` rotates the probe in the render,
/// `analytic_env` in the exact answer: they differ only to show the check can fail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FurnaceSetup {
    pub size_px: u32,
    pub light_rows: usize,
    /// Rows of the probe written to EXR (2:1).
    pub probe_rows: usize,
    pub threads: usize,
    pub render_env: EnvRotation,
    pub analytic_env: EnvRotation,
}

impl FurnaceSetup {
    pub fn new(size_px: u32) -> FurnaceSetup {
        FurnaceSetup {
            size_px,
            light_rows: 32,
            probe_rows: 128,
            threads: 0,
            render_env: EnvRotation::default(),
            analytic_env: EnvRotation::default(),
        }
    }
}

const SPHERE_RADIUS_M: f64 = 0.04;

/// The bench's furnace figure at `size_px` × `size_px`; the bound is 0.003.
pub fn furnace_check(size_px: u32) -> Result<FurnaceCheck, GroundTruthError> {
    furnace_check_with(&FurnaceSetup::new(size_px))
}

pub fn furnace_check_with(setup: &FurnaceSetup) -> Result<FurnaceCheck, GroundTruthError> {
    let bvh = Bvh::build(&uv_sphere(SPHERE_RADIUS_M, 96, 48))?;
    // Seen from off every axis, the sphere filling most of the frame.
    let camera = Camera::look_at(setup.size_px, setup.size_px, 0.5, [0.12, -0.1, 0.11], [0.0; 3], [0.0, 0.0, 1.0])?;
    let uniform = UniformProbe::new([0.8, 1.0, 1.25])?;
    let cosine = CosineProbe::with_up([1.0, 1.0, 1.0], [0.9, -0.6, 0.3], [1.0, 0.5, 1.0])?;
    let (u_err, pixels) = one_probe(setup, &bvh, &camera, &uniform, "uniform")?;
    let (c_err, _) = one_probe(setup, &bvh, &camera, &cosine, "cosine")?;
    Ok(FurnaceCheck { uniform_rel_error: u_err, cosine_rel_error: c_err, max_rel_error: u_err.max(c_err), object_pixels: pixels })
}

/// Writes the analytic probe to EXR, reads it back, renders, and compares.
fn one_probe(setup: &FurnaceSetup, bvh: &Bvh, camera: &Camera, probe: &dyn AnalyticProbe, name: &str) -> Result<(f64, usize), GroundTruthError> {
    let rows = setup.probe_rows.max(1);
    let read_back = through_exr(&probe.to_latlong(2 * rows, rows)?, name)?;
    let options = RenderOptions { mode: RenderMode::Reference, samples_per_pixel: 1, threads: setup.threads, seed: 0, light_rows: setup.light_rows };
    let surface = Surface::Lambertian { albedo: [1.0; 3] };
    let image = render_ground_truth_with_bvh(bvh, surface, &read_back, &setup.render_env, camera, &options, None)?;
    let (mut worst, mut pixels) = (0.0f64, 0usize);
    for row in 0..camera.height_px {
        for col in 0..camera.width_px {
            let Some((rendered, true)) = image.pixel(col, row) else { continue };
            let ray = camera.ray_through_pixel(col as f64, row as f64)?;
            let Some(hit) = bvh.closest_hit(&ray) else { continue };
            let e = probe.irradiance(setup.analytic_env.to_probe(hit.shading_normal));
            for c in 0..3 {
                let expected = e[c] / std::f64::consts::PI;
                worst = worst.max((rendered[c] - expected).abs() / expected);
            }
            pixels += 1;
        }
    }
    if pixels == 0 {
        return Err(GroundTruthError::InvalidOption { name: "size_px", value: setup.size_px.to_string(), reason: "no object pixels to compare".into() });
    }
    Ok((worst, pixels))
}

fn through_exr(probe: &LatLongProbe, name: &str) -> Result<LatLongProbe, GroundTruthError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let path: PathBuf = std::env::temp_dir().join(format!(
        "vilcap-furnace-{}-{}-{name}.exr",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    write_probe_exr(&path, probe, ExrPrecision::F32)?;
    let read = read_probe_exr(&path);
    let _ = std::fs::remove_file(&path);
    Ok(read?)
}
