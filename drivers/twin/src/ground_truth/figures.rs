//! The ground-truth figures beyond the furnace: Preview's speed and its distance from
//! Reference, Reference's own error, and the probe convention seen in a mirrored
//! sphere. Each is a function the bench calls; the unit tests call them small.
//!
//! The "real-looking" scene (`preview_scene_*`): the built-in `default_object` (a bumpy
//! 40 mm sphere, 9 024 triangles, so it shadows itself) in the project's material
//! (ρ = (0.55, 0.42, 0.30), F0 = 0.04, α = 0.25), under a procedural 512 × 256 lat-long
//! probe: a smooth sky (brighter toward the horizon, a dim ground below) and a sun of
//! 1° radius at 35° elevation that gives about half the irradiance of a surface facing
//! it, turned by R_env = spin 0.4 rad.

use std::time::Instant;

use vilcap_scene::material::Material;
use vilcap_scene::mesh::builtin::default_object;
use vilcap_scene::mesh::Mesh;
use vilcap_scene::probe::{direction_from_uv, texel_centre_uv, EnvRotation, LatLongProbe};

use super::error::GroundTruthError;
use super::mirror::{MirrorReflectance, MirrorSphere};
use super::options::{Image, RenderMode, RenderOptions, Surface, DEFAULT_LIGHT_ROWS};
use super::render::{prepare_preview_lights, render_ground_truth_scene, render_ground_truth_with_bvh, render_preview_prepared, GroundTruthScene};
use crate::geometry::vec3::{add_scaled, dot, normalized, sub};
use crate::geometry::{Bvh, Camera};

/// Unit direction of the preview probe's sun, probe frame (35° elevation).
fn sun_direction() -> [f64; 3] {
    let (elev, az) = (35f64.to_radians(), 0.6f64);
    [elev.cos() * az.cos(), elev.cos() * az.sin(), elev.sin()]
}

/// The preview figures' probe (module doc), `2·rows × rows` texels.
pub fn preview_scene_probe(rows: usize) -> Result<LatLongProbe, GroundTruthError> {
    let sun = sun_direction();
    let sun_cos = 1.0f64.to_radians().cos();
    Ok(LatLongProbe::from_fn(2 * rows, rows, |d| {
        let z = d[2];
        let sky = if z >= 0.0 {
            // Zenith deep blue, horizon pale: a smooth gradient in elevation.
            let t = (1.0 - z).powi(3);
            [0.25 + 0.75 * t, 0.45 + 0.6 * t, 1.0 + 0.4 * t]
        } else {
            [0.18, 0.14, 0.10]
        };
        if dot(d, sun) >= sun_cos {
            [sky[0] + 4000.0, sky[1] + 3600.0, sky[2] + 3000.0]
        } else {
            sky
        }
    })?)
}

pub fn preview_scene_material() -> Result<Material, GroundTruthError> {
    Ok(Material::new([0.55, 0.42, 0.30], [0.04; 3], 0.25)?)
}

/// The camera of the preview figures: the object fills about half the frame.
pub fn preview_scene_camera(size_px: u32) -> Result<Camera, GroundTruthError> {
    Ok(Camera::look_at(size_px, size_px, 0.5, [0.15, -0.11, 0.08], [0.0; 3], [0.0, 0.0, 1.0])?)
}

fn preview_scene_env() -> Result<EnvRotation, GroundTruthError> {
    Ok(EnvRotation::spin(0.4)?)
}

/// RMS relative difference over the pixels `mask` marks, all channels:
///
/// ```text
/// e = √(Σ (ŷ − y)²) / √(Σ y²)
/// ```
pub fn rms_rel_difference(estimate: &Image, reference: &Image, mask: &[bool]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((e, r), &m) in estimate.rgb.iter().zip(&reference.rgb).zip(mask) {
        if m {
            for c in 0..3 {
                num += (e[c] - r[c]).powi(2);
                den += r[c].powi(2);
            }
        }
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        f64::INFINITY
    }
}

struct PreviewScene {
    bvh: Bvh,
    material: Material,
    probe: LatLongProbe,
    env: EnvRotation,
    camera: Camera,
}

fn preview_scene(size_px: u32) -> Result<PreviewScene, GroundTruthError> {
    Ok(PreviewScene {
        bvh: Bvh::build(&default_object())?,
        material: preview_scene_material()?,
        probe: preview_scene_probe(256)?,
        env: preview_scene_env()?,
        camera: preview_scene_camera(size_px)?,
    })
}

impl PreviewScene {
    fn ground_truth(&self) -> GroundTruthScene<'_> {
        GroundTruthScene { bvh: &self.bvh, surface: Surface::Material(&self.material), probe: &self.probe, env: &self.env, mask: None, mirror_spheres: &[] }
    }

    fn render(&self, options: &RenderOptions) -> Result<Image, GroundTruthError> {
        render_ground_truth_with_bvh(&self.bvh, Surface::Material(&self.material), &self.probe, &self.env, &self.camera, options, None)
    }
}

/// [ground_truth_preview_secs]: how long a Preview render of the preview scene takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewTiming {
    pub size_px: u32,
    /// Wall-clock seconds of the faster of two Preview renders of a view, the scene's
    /// BVH and Preview lights (light grid and shadow maps, `prepare_preview_lights`)
    /// made once before, as a viewer keeps them across views: none depends on the view.
    pub preview_secs: f64,
    /// The same with the lights made for the render (a scene's first view).
    pub first_view_secs: f64,
    pub object_pixels: usize,
    /// Worker threads used (all the machine has).
    pub threads: usize,
}

/// The bench's [ground_truth_preview_secs] at `size_px` (512 for the figure; bound
/// 1 s on the project's 2-core machine, in a release or dev-opt build). Timing only:
/// no unit test asserts it.
pub fn ground_truth_preview_secs(size_px: u32) -> Result<PreviewTiming, GroundTruthError> {
    let scene = preview_scene(size_px)?;
    let options = RenderOptions { mode: RenderMode::Preview, ..RenderOptions::default() };
    let (mut first_view_secs, mut object_pixels) = (f64::INFINITY, 0);
    for _ in 0..2 {
        let t = Instant::now();
        let image = scene.render(&options)?;
        first_view_secs = first_view_secs.min(t.elapsed().as_secs_f64());
        object_pixels = image.object_mask.iter().filter(|&&m| m).count();
    }
    let ground_truth = scene.ground_truth();
    let lights = prepare_preview_lights(&ground_truth, &options)?;
    let mut preview_secs = f64::INFINITY;
    for _ in 0..2 {
        let t = Instant::now();
        render_preview_prepared(&ground_truth, &scene.camera, &options, &lights)?;
        preview_secs = preview_secs.min(t.elapsed().as_secs_f64());
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    Ok(PreviewTiming { size_px, preview_secs, first_view_secs, object_pixels, threads })
}

/// [ground_truth_preview_rel_error]: Preview against Reference, same scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewAccuracy {
    pub size_px: u32,
    /// RMS relative difference (rms_rel_difference) over object pixels.
    pub rel_error: f64,
    pub object_pixels: usize,
    /// Light cells of each render (after refinement, before horizon splitting).
    pub preview_cells: usize,
    pub reference_cells: usize,
}

/// The bench's [ground_truth_preview_rel_error] at `size_px` (512 for the figure;
/// bound 0.01). Both renders sample pixel centres (1 ray per pixel), so the figure is
/// what Preview's coarser light integration costs. Reference: DEFAULT_LIGHT_ROWS.
pub fn ground_truth_preview_rel_error(size_px: u32) -> Result<PreviewAccuracy, GroundTruthError> {
    let scene = preview_scene(size_px)?;
    let preview = scene.render(&RenderOptions { mode: RenderMode::Preview, ..RenderOptions::default() })?;
    let reference_options = RenderOptions { mode: RenderMode::Reference, light_rows: DEFAULT_LIGHT_ROWS, ..RenderOptions::default() };
    let reference = scene.render(&reference_options)?;
    let object_pixels = reference.object_mask.iter().filter(|&&m| m).count();
    let cells = |options: &RenderOptions| -> Result<usize, GroundTruthError> {
        let s = GroundTruthScene { bvh: &scene.bvh, surface: Surface::Material(&scene.material), probe: &scene.probe, env: &scene.env, mask: None, mirror_spheres: &[] };
        Ok(super::render::light_grid_for(&s, options)?.cells.len())
    };
    Ok(PreviewAccuracy {
        size_px,
        rel_error: rms_rel_difference(&preview, &reference, &reference.object_mask),
        object_pixels,
        preview_cells: cells(&RenderOptions { mode: RenderMode::Preview, ..RenderOptions::default() })?,
        reference_cells: cells(&reference_options)?,
    })
}

/// [ground_truth_reference_mc_rel_error]: Reference's own error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceError {
    pub size_px: u32,
    pub light_rows: usize,
    /// THE FIGURE (bound 0.002): Reference at `light_rows` against Reference at
    /// 2 × `light_rows` (a different, finer grid; both refined the same way), both at
    /// pixel centres, RMS relative over object pixels. It measures the error of the
    /// light integration (grid, horizon cells, BRDF and visibility at cell directions)
    /// of the pixel-centre radiance; the finer grid's own error is about a quarter of it
    /// (second-order quadrature), so the number slightly overstates the error.
    pub rel_error: f64,
    pub samples_per_pixel: u32,
    /// Reported, not bounded: the sub-pixel sampling error of a Reference render with
    /// `samples_per_pixel` Latin-hypercube rays, as the RMS relative difference of two
    /// seeds / √2 (0 for 1 ray: the pixel centre is deterministic). It is dominated by
    /// silhouette and shadow-edge pixels and falls with the image size and the rays.
    pub pixel_rel_error: f64,
    pub object_pixels: usize,
}

/// The bench's [ground_truth_reference_mc_rel_error] (bound 0.002 on `rel_error`) for
/// Reference at `light_rows` on the preview scene at `size_px`; `samples_per_pixel` > 1
/// also measures the (reported) sub-pixel sampling error.
pub fn ground_truth_reference_mc_rel_error(size_px: u32, light_rows: usize, samples_per_pixel: u32) -> Result<ReferenceError, GroundTruthError> {
    let scene = preview_scene(size_px)?;
    let at = |rows: usize, spp: u32, seed: u64| {
        scene.render(&RenderOptions { mode: RenderMode::Reference, light_rows: rows, samples_per_pixel: spp, seed, threads: 0 })
    };
    let coarse = at(light_rows, 1, 0)?;
    let fine = at(2 * light_rows, 1, 0)?;
    let rel_error = rms_rel_difference(&coarse, &fine, &fine.object_mask);
    let pixel_rel_error = if samples_per_pixel > 1 {
        let a = at(light_rows, samples_per_pixel, 1)?;
        let b = at(light_rows, samples_per_pixel, 2)?;
        rms_rel_difference(&a, &b, &b.object_mask) / 2f64.sqrt()
    } else {
        0.0
    };
    Ok(ReferenceError {
        size_px,
        light_rows,
        rel_error,
        samples_per_pixel,
        pixel_rel_error,
        object_pixels: fine.object_mask.iter().filter(|&&m| m).count(),
    })
}

/// [probe_convention_offset_px]: a hot probe texel seen in a mirrored sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeConventionCheck {
    /// |measured − predicted|, pixels. Bound 0.5.
    pub offset_px: f64,
    /// Image position of the texel centre's direction by the convention (x, y).
    pub predicted_px: [f64; 2],
    /// Intensity centroid of the hot spot in the render.
    pub measured_px: [f64; 2],
    /// (row, col) of the hot texel and the probe's size.
    pub hot_texel: (usize, usize),
    pub probe_size: (usize, usize),
}

/// The mirror point of `sphere` that reflects light arriving from unit board direction
/// `light_dir` (pointing from the sphere toward the light) into the eye at `eye_m`: the
/// point x = c + r n whose normal bisects the directions to the eye and to the light,
///
/// ```text
/// n = normalise( normalise(eye − (c + r n)) + light_dir )
/// ```
///
/// solved by fixed-point iteration (a contraction with rate about r / |eye − c| < 1 for
/// an eye outside the sphere). `None` if it does not settle or the point is not seen.
pub fn mirror_point_m(sphere: &MirrorSphere, eye_m: [f64; 3], light_dir: [f64; 3]) -> Option<[f64; 3]> {
    let light = normalized(light_dir)?;
    let mut n = normalized(add_scaled(normalized(sub(eye_m, sphere.centre_m))?, light, 1.0))?;
    for _ in 0..200 {
        let x = add_scaled(sphere.centre_m, n, sphere.radius_m);
        let next = normalized(add_scaled(normalized(sub(eye_m, x))?, light, 1.0))?;
        let change = sub(next, n);
        n = next;
        if dot(change, change) < 1e-30 {
            let x = add_scaled(sphere.centre_m, n, sphere.radius_m);
            // Seen: the eye is above the tangent plane there.
            return (dot(sub(eye_m, x), n) > 0.0).then_some(x);
        }
    }
    None
}

/// The check's setup: a 32 × 16 probe black but for texel (7, 11) (near the equator,
/// so the texel is nearly square in direction space), R_env = spin 0.9 rad, a perfect
/// mirror of 40 mm radius at the origin seen from 0.3 m by a 128 × 128 camera placed
/// 30° off the hot texel's direction (so the spot sits near the disc's centre, where
/// the map from direction to image is nearly linear), 64 Latin-hypercube rays per pixel.
pub const CONVENTION_HOT_TEXEL: (usize, usize) = (7, 11);
const CONVENTION_PROBE_ROWS: usize = 16;

/// The bench's [probe_convention_offset_px] (bound 0.5 px).
pub fn probe_convention_offset_px() -> Result<ProbeConventionCheck, GroundTruthError> {
    probe_convention_check_with(&EnvRotation::spin(0.9)?, &EnvRotation::spin(0.9)?, direction_from_uv)
}

/// As [`probe_convention_offset_px`], with the render's R_env, and the prediction's
/// R_env and (u, v) → direction formula given separately: a wrong formula or rotation
/// in the prediction must show as a large offset.
pub fn probe_convention_check_with(
    render_env: &EnvRotation,
    predict_env: &EnvRotation,
    predict_direction: impl Fn(f64, f64) -> [f64; 3],
) -> Result<ProbeConventionCheck, GroundTruthError> {
    let (rows, (hot_row, hot_col)) = (CONVENTION_PROBE_ROWS, CONVENTION_HOT_TEXEL);
    let cols = 2 * rows;
    let mut probe = LatLongProbe::constant(cols, rows, [0.0; 3])?;
    probe.rgb_mut()[hot_row * cols + hot_col] = [1.0; 3];
    let sphere = MirrorSphere::new([0.0; 3], 0.04, MirrorReflectance::Perfect)?;
    // The camera: 30° off the (true) hot direction, about the board z axis, 0.3 m away.
    let (u, v) = texel_centre_uv(hot_row, hot_col, cols, rows);
    let light_true = render_env.to_board(direction_from_uv(u, v));
    let (s, c) = (30f64.to_radians()).sin_cos();
    let toward_eye = [c * light_true[0] - s * light_true[1], s * light_true[0] + c * light_true[1], light_true[2]];
    let eye = add_scaled(sphere.centre_m, toward_eye, 0.3);
    let camera = Camera::look_at(128, 128, 0.343, eye, sphere.centre_m, [0.0, 0.0, 1.0])?;
    let bvh = Bvh::build(&Mesh::default())?;
    let scene = GroundTruthScene {
        bvh: &bvh,
        surface: Surface::Lambertian { albedo: [0.0; 3] },
        probe: &probe,
        env: render_env,
        mask: None,
        mirror_spheres: std::slice::from_ref(&sphere),
    };
    let options = RenderOptions { mode: RenderMode::Reference, samples_per_pixel: 64, seed: 7, light_rows: rows, threads: 0 };
    let image = render_ground_truth_scene(&scene, &camera, &options)?;
    let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
    for row in 0..image.height {
        for col in 0..image.width {
            let p = image.rgb[(row * image.width + col) as usize];
            let w = (p[0] + p[1] + p[2]) / 3.0;
            sx += w * col as f64;
            sy += w * row as f64;
            sw += w;
        }
    }
    let invalid = |reason: &str| GroundTruthError::InvalidOption { name: "probe convention check", value: format!("texel {:?}", (hot_row, hot_col)), reason: reason.into() };
    if !(sw > 0.0) {
        return Err(invalid("the hot texel is not seen in the mirror"));
    }
    let measured_px = [sx / sw, sy / sw];
    let light_predicted = predict_env.to_board(predict_direction(u, v));
    let x = mirror_point_m(&sphere, eye, light_predicted).ok_or_else(|| invalid("no mirror point for the predicted direction"))?;
    let predicted_px = camera.project(x).ok_or_else(|| invalid("the predicted mirror point is behind the camera"))?;
    let offset_px = (measured_px[0] - predicted_px[0]).hypot(measured_px[1] - predicted_px[1]);
    Ok(ProbeConventionCheck { offset_px, predicted_px, measured_px, hot_texel: (hot_row, hot_col), probe_size: (cols, rows) })
}

