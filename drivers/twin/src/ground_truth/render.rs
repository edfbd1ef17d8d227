//! `render_ground_truth`: camera rays, shading, and the image cut into row blocks that
//! worker threads (std::thread::scope) take from a shared counter. Every pixel depends
//! only on its own index and the seed, so any thread count gives the same image bit
//! for bit.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use vilcap_scene::mesh::Mesh;
use vilcap_scene::probe::EnvRotation;

use super::error::GroundTruthError;
use super::light_grid::{LightGrid, Refinement};
use super::mirror::MirrorSphere;
use super::occluders::Occluders;
use super::options::{Image, RenderMode, RenderOptions, Surface, PREVIEW_LIGHT_ROWS};
use super::preview::{PreviewLights, PreviewShader};
use super::shade::{Scratch, Shader};
use super::source::ProbeSource;
use crate::geometry::{Bvh, Camera, Ray};

/// Rows per work block: small enough to balance two to sixteen threads over a
/// 64-row image, large enough that handing out blocks costs nothing.
const BLOCK_ROWS: usize = 4;
/// Rows per work block in Preview, whose images are larger: its pixels read shadow
/// maps, and a tile of neighbouring pixels (`TILE_COLS` wide, a block high) reads the
/// same few texels of each map while they are in cache.
const PREVIEW_BLOCK_ROWS: usize = 16;
const TILE_COLS: usize = 16;

/// Board-frame direction mask of the restricted reference: true = the rig lit it.
pub type DirectionMask<'m> = &'m (dyn Fn([f64; 3]) -> bool + Sync);

/// Everything a ground-truth render shows, in the board frame.
#[derive(Clone, Copy)]
pub struct GroundTruthScene<'a> {
    pub bvh: &'a Bvh,
    pub surface: Surface<'a>,
    /// The distant light, in the probe frame.
    pub probe: &'a (dyn ProbeSource + Sync),
    /// R_env: board → probe.
    pub env: &'a EnvRotation,
    /// `None` = the full reference; `Some` keeps only the directions it allows.
    pub mask: Option<DirectionMask<'a>>,
    /// Mirrored spheres (mirror.rs), seen by camera rays only.
    pub mirror_spheres: &'a [MirrorSphere],
}

/// Renders the object (`mesh`, board frame) under `probe` as a distant light seen
/// through `camera` (its "world" is the board frame). `mask`, when given, keeps only
/// the board-frame directions it allows (the "restricted" reference).
pub fn render_ground_truth(
    mesh: &Mesh,
    surface: Surface<'_>,
    probe: &(dyn ProbeSource + Sync),
    env: &EnvRotation,
    camera: &Camera,
    options: &RenderOptions,
    mask: Option<DirectionMask<'_>>,
) -> Result<Image, GroundTruthError> {
    let bvh = Bvh::build(mesh)?;
    render_ground_truth_with_bvh(&bvh, surface, probe, env, camera, options, mask)
}

/// As [`render_ground_truth`], with a BVH built once for several renders.
pub fn render_ground_truth_with_bvh(
    bvh: &Bvh,
    surface: Surface<'_>,
    probe: &(dyn ProbeSource + Sync),
    env: &EnvRotation,
    camera: &Camera,
    options: &RenderOptions,
    mask: Option<DirectionMask<'_>>,
) -> Result<Image, GroundTruthError> {
    let scene = GroundTruthScene { bvh, surface, probe, env, mask, mirror_spheres: &[] };
    render_ground_truth_scene(&scene, camera, options)
}

/// The light grid a render in `options`' mode uses (public so that a caller can see
/// what it was judged with: rows, cells, refinement).
pub fn light_grid_for(scene: &GroundTruthScene<'_>, options: &RenderOptions) -> Result<LightGrid, GroundTruthError> {
    let rows = match options.mode {
        RenderMode::Preview => PREVIEW_LIGHT_ROWS,
        RenderMode::Reference => options.light_rows,
    };
    Ok(LightGrid::build_refined(scene.probe, scene.env, rows, Some(Refinement::default()), scene.mask)?.with_children())
}

/// Renders a whole [`GroundTruthScene`].
pub fn render_ground_truth_scene(scene: &GroundTruthScene<'_>, camera: &Camera, options: &RenderOptions) -> Result<Image, GroundTruthError> {
    check(options, &scene.surface)?;
    let grid = light_grid_for(scene, options)?;
    let bvh = scene.bvh;
    let threads = thread_count(options);
    let occluders;
    let shader = match options.mode {
        RenderMode::Reference => {
            let size_m = bvh.mesh().bounding_box().map_or(1.0, |b| b.diagonal_m()).max(f64::MIN_POSITIVE);
            // Shadow rays ignore hits nearer than this (self-intersection at the
            // origin): 1e-9 of the object's size, far below any feature, far above
            // rounding.
            occluders = Occluders::build(bvh.mesh(), 1e-9 * size_m);
            AnyShader::Reference(Shader { bvh, occluders: &occluders, grid: &grid, surface: scene.surface })
        }
        RenderMode::Preview => AnyShader::Preview(PreviewShader::new(bvh, &grid, scene.surface, threads)),
    };
    render_with_shader(scene, camera, options, &shader, threads)
}

/// Preview's lights for `scene` (its light grid and shadow maps), to render several
/// views of it with [`render_preview_prepared`].
pub fn prepare_preview_lights(scene: &GroundTruthScene<'_>, options: &RenderOptions) -> Result<PreviewLights, GroundTruthError> {
    let preview = RenderOptions { mode: RenderMode::Preview, ..options.clone() };
    check(&preview, &scene.surface)?;
    Ok(PreviewLights::build(scene.bvh, light_grid_for(scene, &preview)?, thread_count(options)))
}

/// A Preview render of `scene` over lights [`prepare_preview_lights`] made for it:
/// the same image as [`render_ground_truth_scene`] in Preview, without rebuilding them.
pub fn render_preview_prepared(scene: &GroundTruthScene<'_>, camera: &Camera, options: &RenderOptions, lights: &PreviewLights) -> Result<Image, GroundTruthError> {
    let preview = RenderOptions { mode: RenderMode::Preview, ..options.clone() };
    check(&preview, &scene.surface)?;
    let shader = AnyShader::Preview(PreviewShader::with_lights(scene.bvh, lights, scene.surface));
    render_with_shader(scene, camera, &preview, &shader, thread_count(options))
}

fn thread_count(options: &RenderOptions) -> usize {
    match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
}

fn render_with_shader(scene: &GroundTruthScene<'_>, camera: &Camera, options: &RenderOptions, shader: &AnyShader<'_>, threads: usize) -> Result<Image, GroundTruthError> {
    let spp = match options.mode {
        RenderMode::Preview => 1,
        RenderMode::Reference => options.samples_per_pixel,
    };
    let (w, h) = (camera.width_px as usize, camera.height_px as usize);
    let mut rgb = vec![[0.0; 3]; w * h];
    let mut object_mask = vec![false; w * h];
    let mut mirror_mask = vec![false; w * h];
    let block_rows = match options.mode {
        RenderMode::Preview => PREVIEW_BLOCK_ROWS,
        RenderMode::Reference => BLOCK_ROWS,
    };
    let blocks: Vec<Mutex<Option<Block<'_>>>> = rgb
        .chunks_mut(block_rows * w)
        .zip(object_mask.chunks_mut(block_rows * w))
        .zip(mirror_mask.chunks_mut(block_rows * w))
        .enumerate()
        .map(|(b, ((px, mk), mm))| Mutex::new(Some(Block { row0: b * block_rows, rgb: px, object: mk, mirror: mm })))
        .collect();
    let next = AtomicUsize::new(0);
    let tracer = Tracer { shader, scene, camera, spp, seed: options.seed };
    std::thread::scope(|scope| {
        for _ in 0..threads.min(blocks.len()).max(1) {
            scope.spawn(|| {
                let mut scratch = Scratch::default();
                loop {
                    let b = next.fetch_add(1, Ordering::Relaxed);
                    let Some(slot) = blocks.get(b) else { break };
                    // Each block is taken exactly once; a poisoned lock (a panicking
                    // sibling) leaves that block black rather than panicking here.
                    let Some(block) = slot.lock().ok().and_then(|mut s| s.take()) else { continue };
                    let rows_here = block.rgb.len() / w.max(1);
                    for col0 in (0..w).step_by(TILE_COLS) {
                        for r in 0..rows_here {
                            for col in col0..(col0 + TILE_COLS).min(w) {
                                let (row, k) = (block.row0 + r, r * w + col);
                                let p = tracer.pixel(col, row, (row * w + col) as u64, &mut scratch);
                                block.rgb[k] = p.radiance;
                                block.object[k] = p.object;
                                block.mirror[k] = p.mirror;
                            }
                        }
                    }
                }
            });
        }
    });
    drop(blocks);
    Ok(Image { width: camera.width_px, height: camera.height_px, rgb, object_mask, mirror_mask })
}

struct Block<'a> {
    row0: usize,
    rgb: &'a mut [[f64; 3]],
    object: &'a mut [bool],
    mirror: &'a mut [bool],
}

fn check(options: &RenderOptions, surface: &Surface<'_>) -> Result<(), GroundTruthError> {
    let bad = |name, value: String, reason: &str| Err(GroundTruthError::InvalidOption { name, value, reason: reason.into() });
    if options.mode == RenderMode::Reference && options.samples_per_pixel == 0 {
        return bad("samples_per_pixel", "0".into(), "at least one ray per pixel");
    }
    if options.samples_per_pixel > 65_536 {
        return bad("samples_per_pixel", options.samples_per_pixel.to_string(), "more than 65 536 rays per pixel is a mistake");
    }
    if options.mode == RenderMode::Reference && options.light_rows == 0 {
        return bad("light_rows", "0".into(), "the light grid needs at least one row");
    }
    if options.threads > 1024 {
        return bad("threads", options.threads.to_string(), "more than 1024 threads is a mistake");
    }
    if let Surface::Lambertian { albedo } = surface {
        if !albedo.iter().all(|a| a.is_finite() && (0.0..=1.0).contains(a)) {
            return bad("albedo", format!("{albedo:?}"), "every channel must be finite and in [0, 1]");
        }
    }
    Ok(())
}

// Counter-based, so sample k of pixel p is the same on any thread.
use crate::hash::{splitmix64 as hash, unit_from_hash as unit_interval};

struct PixelResult {
    radiance: [f64; 3],
    object: bool,
    mirror: bool,
}

/// What one camera sample hit.
enum Seen {
    Nothing,
    Object([f64; 3]),
    Mirror([f64; 3]),
}

/// Reference's exact shader (shade.rs) or Preview's fast one (preview.rs). One per
/// render, so the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum AnyShader<'a> {
    Reference(Shader<'a>),
    Preview(PreviewShader<'a>),
}

impl AnyShader<'_> {
    fn bvh(&self) -> &Bvh {
        match self {
            AnyShader::Reference(s) => s.bvh,
            AnyShader::Preview(s) => s.bvh,
        }
    }

    fn radiance(&self, hit: &crate::geometry::Hit, wo: [f64; 3], scratch: &mut Scratch) -> [f64; 3] {
        match self {
            AnyShader::Reference(s) => s.radiance(hit, wo, scratch),
            AnyShader::Preview(s) => {
                let (rows, preview) = scratch.for_preview();
                s.radiance(hit, wo, rows, preview)
            }
        }
    }
}

struct Tracer<'a> {
    shader: &'a AnyShader<'a>,
    scene: &'a GroundTruthScene<'a>,
    camera: &'a Camera,
    spp: u32,
    seed: u64,
}

impl Tracer<'_> {
    /// The first thing along `ray`: the mesh or a mirror, whichever is nearer.
    fn trace(&self, ray: &Ray, scratch: &mut Scratch, depth: u32) -> Seen {
        let hit = self.shader.bvh().closest_hit(ray);
        let mirror = self
            .scene
            .mirror_spheres
            .iter()
            .filter_map(|s| s.intersect(ray, 0.0).map(|t| (t, s)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match (hit, mirror) {
            (Some(h), m) if m.is_none_or(|(t, _)| h.t_m <= t) => Seen::Object(self.shader.radiance(&h, ray.dir.map(|d| -d), scratch)),
            (_, Some((t, sphere))) => {
                let (x, r, f) = sphere.reflect(ray, t);
                let Ok(reflected) = Ray::new(x, r) else { return Seen::Mirror([0.0; 3]) };
                // A ray leaving the sphere outward cannot meet it again; the object (or
                // another sphere, once) may be in the way.
                let l = if depth < 2 {
                    match self.trace(&Ray { origin_m: reflected.at(1e-9 * sphere.radius_m), ..reflected }, scratch, depth + 1) {
                        Seen::Object(l) | Seen::Mirror(l) => l,
                        Seen::Nothing => self.probe_radiance(r),
                    }
                } else {
                    self.probe_radiance(r)
                };
                Seen::Mirror([0, 1, 2].map(|c| f[c] * l[c]))
            }
            _ => Seen::Nothing,
        }
    }

    fn probe_radiance(&self, dir_board: [f64; 3]) -> [f64; 3] {
        if self.scene.mask.is_some_and(|allowed| !allowed(dir_board)) {
            return [0.0; 3];
        }
        self.scene.probe.radiance_toward(self.scene.env.to_probe(dir_board))
    }

    fn sample(&self, x: f64, y: f64, scratch: &mut Scratch) -> Seen {
        match self.camera.ray_through_pixel(x, y) {
            Ok(ray) => self.trace(&ray, scratch, 0),
            Err(_) => Seen::Nothing,
        }
    }

    /// Pixel (col, row); its centre is at (col, row) in image coordinates (pixel centres
    /// at integers, as the calibration module has it).
    fn pixel(&self, col: usize, row: usize, index: u64, scratch: &mut Scratch) -> PixelResult {
        let (x, y) = (col as f64, row as f64);
        let centre = self.sample(x, y, scratch);
        let (object, mirror) = (matches!(centre, Seen::Object(_)), matches!(centre, Seen::Mirror(_)));
        let value = |s: Seen| match s {
            Seen::Object(l) | Seen::Mirror(l) => l,
            Seen::Nothing => [0.0; 3],
        };
        if self.spp <= 1 {
            return PixelResult { radiance: value(centre), object, mirror };
        }
        // Latin hypercube: sample k in x-stratum k and y-stratum perm(k), jittered.
        let n = self.spp as usize;
        let base = hash(self.seed ^ hash(index));
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = (hash(base ^ (i as u64).wrapping_mul(0x2545_F491_4F6C_DD1D)) % (i as u64 + 1)) as usize;
            perm.swap(i, j);
        }
        let mut sum = [0.0; 3];
        for (k, &pk) in perm.iter().enumerate() {
            let jx = unit_interval(hash(base ^ (2 * k as u64 + 1)));
            let jy = unit_interval(hash(base ^ (2 * k as u64 + 2)));
            let dx = (k as f64 + jx) / n as f64 - 0.5;
            let dy = (pk as f64 + jy) / n as f64 - 0.5;
            let l = value(self.sample(x + dx, y + dy, scratch));
            for c in 0..3 {
                sum[c] += l[c];
            }
        }
        PixelResult { radiance: sum.map(|s| s / n as f64), object, mirror }
    }
}
