//! `render_ground_truth`: camera rays, shading, and the split of the image into row
//! blocks over `std::thread::scope`. Every pixel depends only on its own index and the
//! seed, so any thread count gives the same image bit for bit.

use vilcap_scene::mesh::Mesh;
use vilcap_scene::probe::EnvRotation;

use super::error::GroundTruthError;
use super::light_grid::LightGrid;
use super::options::{Image, RenderMode, RenderOptions, Surface, PREVIEW_LIGHT_ROWS};
use super::shade::Shader;
use super::source::ProbeSource;
use crate::geometry::{Bvh, Camera};

/// Rows per work block: small enough to balance two to sixteen threads over a
/// 64-row image, large enough that handing out blocks costs nothing.
const BLOCK_ROWS: usize = 4;

/// A block of rows: its first row, its pixels and its mask.
type Block<'a> = (usize, &'a mut [[f64; 3]], &'a mut [bool]);

/// Renders the object (`mesh`, board frame) under `probe` as a distant light seen
/// through `camera` (its "world" is the board frame). `mask`, when given, keeps only
/// the board-frame directions it allows (the "restricted" reference).
pub fn render_ground_truth(
    mesh: &Mesh,
    surface: Surface<'_>,
    probe: &dyn ProbeSource,
    env: &EnvRotation,
    camera: &Camera,
    options: &RenderOptions,
    mask: Option<&dyn Fn([f64; 3]) -> bool>,
) -> Result<Image, GroundTruthError> {
    let bvh = Bvh::build(mesh)?;
    render_ground_truth_with_bvh(&bvh, surface, probe, env, camera, options, mask)
}

/// As [`render_ground_truth`], with a BVH built once for several renders.
pub fn render_ground_truth_with_bvh(
    bvh: &Bvh,
    surface: Surface<'_>,
    probe: &dyn ProbeSource,
    env: &EnvRotation,
    camera: &Camera,
    options: &RenderOptions,
    mask: Option<&dyn Fn([f64; 3]) -> bool>,
) -> Result<Image, GroundTruthError> {
    check(options, &surface)?;
    let (rows, split, spp) = match options.mode {
        RenderMode::Preview => (PREVIEW_LIGHT_ROWS, false, 1),
        RenderMode::Reference => (options.light_rows, true, options.samples_per_pixel),
    };
    let mut grid = LightGrid::build(probe, env, rows, mask)?;
    if split {
        grid = grid.with_children();
    }
    let size_m = bvh.mesh().bounding_box().map_or(1.0, |b| b.diagonal_m()).max(f64::MIN_POSITIVE);
    let shader = Shader { bvh, grid: &grid, surface, split, self_hit_m: 1e-9 * size_m };
    let (w, h) = (camera.width_px as usize, camera.height_px as usize);
    let mut rgb = vec![[0.0; 3]; w * h];
    let mut object_mask = vec![false; w * h];
    let threads = match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    // Round-robin blocks: thread t takes blocks t, t + threads, …
    let mut work: Vec<Vec<Block<'_>>> = (0..threads).map(|_| Vec::new()).collect();
    for (b, (px, mk)) in rgb.chunks_mut(BLOCK_ROWS * w).zip(object_mask.chunks_mut(BLOCK_ROWS * w)).enumerate() {
        work[b % threads].push((b * BLOCK_ROWS, px, mk));
    }
    let seed = options.seed;
    std::thread::scope(|scope| {
        for blocks in work {
            let shader = &shader;
            scope.spawn(move || {
                for (row0, px, mk) in blocks {
                    for (k, (out, hit_mask)) in px.iter_mut().zip(mk.iter_mut()).enumerate() {
                        let (row, col) = (row0 + k / w, k % w);
                        (*out, *hit_mask) = pixel(shader, camera, col, row, spp, seed, (row * w + col) as u64);
                    }
                }
            });
        }
    });
    Ok(Image { width: camera.width_px, height: camera.height_px, rgb, object_mask })
}

fn check(options: &RenderOptions, surface: &Surface<'_>) -> Result<(), GroundTruthError> {
    let bad = |name, value: String, reason: &str| Err(GroundTruthError::InvalidOption { name, value, reason: reason.into() });
    if options.mode == RenderMode::Reference && options.samples_per_pixel == 0 {
        return bad("samples_per_pixel", "0".into(), "at least one ray per pixel");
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

/// splitmix64: a counter-based hash, so sample k of pixel p is the same on any thread.
fn hash(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn unit_interval(z: u64) -> f64 {
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// (radiance, centre ray hits) of pixel (col, row); its centre is at (col, row) in image
/// coordinates (pixel centres at integers, as the calibration module has it).
fn pixel(shader: &Shader<'_>, camera: &Camera, col: usize, row: usize, spp: u32, seed: u64, index: u64) -> ([f64; 3], bool) {
    let trace = |x: f64, y: f64| -> Option<[f64; 3]> {
        let ray = camera.ray_through_pixel(x, y).ok()?;
        let hit = shader.bvh.closest_hit(&ray)?;
        Some(shader.radiance(&hit, ray.dir.map(|d| -d)))
    };
    let (x, y) = (col as f64, row as f64);
    let centre = trace(x, y);
    if spp <= 1 {
        return (centre.unwrap_or([0.0; 3]), centre.is_some());
    }
    // Latin hypercube: sample k in x-stratum k and y-stratum perm(k), jittered.
    let n = spp as usize;
    let base = hash(seed ^ hash(index));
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
        if let Some(l) = trace(x + dx, y + dy) {
            for c in 0..3 {
                sum[c] += l[c];
            }
        }
    }
    (sum.map(|s| s / n as f64), centre.is_some())
}
