//! The SLF core's speed: one 1024 × 768 HDR image into the SLF of the Stanford bunny
//! (Debian glmark2-data's `bunny.obj`, 34 835 vertices, loaded and repaired by the
//! scene crate's mesh loader, area-weighted normals), per representation: sampling
//! (projection, depth test, masks, bilinear samples; `vilcap_slf::sampling`) plus
//! `incorporate`, the median over `TIMED_IMAGES` views after `WARMUP_IMAGES` (an SVD
//! with fewer columns than its working rank is not representative).
//!
//! The images are synthetic: the bunny, scaled to a 0.25 m diagonal, rendered by a
//! small rasteriser here from a smooth view-dependent function of each vertex's
//! position and normal (a diffuse term, a broad highlight), in front of a smooth
//! background, with the top rows masked as a rig mask would. Only the timing is judged;
//! the values are finite and vary as a capture's would.

use std::path::Path;
use std::time::Instant;

use crate::bench::figure::{Bound, Figure, Kind};
use crate::bench::slf_heldout::{wls_config, JUDGED_LAYOUT};
use vilcap_scene::mesh::{load_mesh, repair};
use vilcap_slf::sampling::{HdrImage, Intrinsics, PinholeCamera, RigidTransform, Sampler, SamplingConfig};
use vilcap_slf::surface::{SurfaceGeometry, SurfaceLightField, SvdField, SvdFieldConfig, WlsField};

/// Installed by scripts/setup.sh (Debian package glmark2-data).
pub const BUNNY_PATH: &str = "/usr/share/glmark2/models/bunny.obj";
pub const WIDTH_PX: usize = 1024;
pub const HEIGHT_PX: usize = 768;
pub const WARMUP_IMAGES: usize = 8;
pub const TIMED_IMAGES: usize = 9;
const DIAGONAL_M: f64 = 0.25;
const DISTANCE_M: f64 = 0.6;
const FOCAL_PX: f64 = 1400.0;
const MASKED_ROWS: usize = 12;

pub fn figures(_accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    if !timing {
        return Ok(Vec::new());
    }
    let geometry = bunny()?;

    let mut sampler = Sampler::new(SamplingConfig::default()).map_err(|e| e.to_string())?;
    let mut wls = WlsField::new(geometry.clone(), wls_config(JUDGED_LAYOUT)?).map_err(|e| e.to_string())?;
    let mut svd = SvdField::new(geometry.clone(), SvdFieldConfig { rank: 4, ..Default::default() }).map_err(|e| e.to_string())?;
    let (mut t_sample, mut t_wls, mut t_svd) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..WARMUP_IMAGES + TIMED_IMAGES {
        // Rendered outside the timing, one at a time.
        let scene = Scene::new(&geometry, k)?;
        let image = HdrImage { width: WIDTH_PX, height: HEIGHT_PX, rgb: &scene.rgb, valid: &scene.valid, variance: None };
        let t0 = Instant::now();
        let stats = sampler.sample(&geometry, &scene.camera, &image).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        if stats.seen == 0 {
            return Err(format!("view {k} sees no vertex of the bunny: {stats:?}"));
        }
        wls.incorporate(&sampler.view(k)).map_err(|e| e.to_string())?;
        let t2 = Instant::now();
        svd.incorporate(&sampler.view(k)).map_err(|e| e.to_string())?;
        let t3 = Instant::now();
        if k >= WARMUP_IMAGES {
            t_sample.push(ms(t1 - t0));
            t_wls.push(ms(t2 - t1) + ms(t1 - t0));
            t_svd.push(ms(t3 - t2) + ms(t1 - t0));
        }
    }
    let t = Kind::Timing;
    let (viewer_orbiting, viewer_still) = viewer_fps(&geometry, &mut wls, WARMUP_IMAGES + TIMED_IMAGES)?;
    Ok(vec![
        Figure::new("bunny_vertices", geometry.vertex_count() as f64, "vertices", Bound::Reported, t),
        Figure::new("sampling_ms", median(&t_sample), "ms", Bound::Reported, t),
        // Per image: its sampling plus its incorporation.
        Figure::new("incorporate_ms_wls", median(&t_wls), "ms", Bound::AtMost(50.0), t),
        Figure::new("incorporate_ms_svd", median(&t_svd), "ms", Bound::AtMost(200.0), t),
        // Reported, not judged: on lavapipe (Mesa's software Vulkan, what CI has) these
        // are CPU figures; the seed's 200 fps is for a GPU machine.
        Figure::new("viewer_fps_1080p", viewer_orbiting, "fps", Bound::Reported, t),
        Figure::new("viewer_fps_1080p_still", viewer_still, "fps", Bound::Reported, t),
    ])
}

/// The viewer's frame rate at 1920 × 1080 on its offscreen pipeline (vilcap-viewer,
/// the window's pipeline and shader) drawing the bunny's WLS SLF: orbiting (the eye
/// turns 1° a frame, so every vertex's radiance is evaluated again on the CPU and
/// uploaded), and with the view held still (the GPU's draw alone). Each frame waits for
/// the GPU. On the default adapter: lavapipe (software) where there is no GPU.
fn viewer_fps(geometry: &SurfaceGeometry, wls: &mut WlsField, images: usize) -> Result<(f64, f64), String> {
    let snapshot = vilcap_slf::format::SlfSnapshot {
        sequence: images as u64,
        images: images as u64,
        geometry: geometry.snapshot(),
        parts: vec![vilcap_slf::format::PartSnapshot { camera_position: "cam0".into(), model: wls.snapshot_model().map_err(|e| e.to_string())? }],
    };
    let loaded = vilcap_viewer::Loaded::new(snapshot, Path::new("bunny")).map_err(|e| e.to_string())?;
    let mut offscreen = vilcap_viewer::Offscreen::new(1920, 1080).map_err(|e| format!("the viewer's offscreen pipeline at 1920 × 1080: {e}"))?;
    let state = vilcap_viewer::ViewState::default();
    offscreen.frame_rate(&loaded, &state, 10, 1.0).map_err(|e| format!("the viewer's frame rate: {e}"))
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// The bunny, centred on its bounding box and scaled to `DIAGONAL_M`.
pub fn bunny() -> Result<SurfaceGeometry, String> {
    if !Path::new(BUNNY_PATH).exists() {
        return Err(format!("{BUNNY_PATH} is missing: install Debian's glmark2-data (scripts/setup.sh does)"));
    }
    let loaded = load_mesh(Path::new(BUNNY_PATH)).map_err(|e| e.to_string())?;
    let (mut mesh, _) = repair(loaded.mesh);
    let bounds = mesh.bounding_box().ok_or("the bunny has no vertices")?;
    let (centre, scale) = (bounds.centre_m(), DIAGONAL_M / bounds.diagonal_m());
    for p in mesh.positions_m.iter_mut() {
        *p = [0, 1, 2].map(|c| (p[c] - centre[c]) * scale);
    }
    let normals: Vec<[f64; 3]> = mesh.vertex_normals_area_weighted().into_iter().map(|n| if n == [0.0; 3] { [0.0, 1.0, 0.0] } else { n }).collect();
    SurfaceGeometry::new(mesh.positions_m, &normals, mesh.triangles).map_err(|e| e.to_string())
}

struct Scene {
    camera: PinholeCamera,
    rgb: Vec<[f32; 3]>,
    valid: Vec<bool>,
}

impl Scene {
    /// View `k`: eyes on a spiral around the bunny's up axis (+y), 10° to 60° up.
    fn new(geometry: &SurfaceGeometry, k: usize) -> Result<Scene, String> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let n = (WARMUP_IMAGES + TIMED_IMAGES) as f64;
        let elevation = (10.0 + 50.0 * (k as f64 + 0.5) / n).to_radians();
        let azimuth = golden * k as f64;
        let dir = [elevation.cos() * azimuth.cos(), elevation.sin(), elevation.cos() * azimuth.sin()];
        let eye = dir.map(|d| d * DISTANCE_M);
        let camera_from_object = RigidTransform::look_at(eye, [0.0; 3], [0.0, 1.0, 0.0]).ok_or("a degenerate view")?;
        let intrinsics = Intrinsics { fx: FOCAL_PX, fy: FOCAL_PX, cx: (WIDTH_PX as f64 - 1.0) / 2.0, cy: (HEIGHT_PX as f64 - 1.0) / 2.0, width: WIDTH_PX, height: HEIGHT_PX };
        let camera = PinholeCamera { intrinsics, camera_from_object };
        let rgb = render(geometry, &camera, eye);
        let valid = (0..WIDTH_PX * HEIGHT_PX).map(|i| i / WIDTH_PX >= MASKED_ROWS).collect();
        Ok(Scene { camera, rgb, valid })
    }
}

/// A smooth radiance toward the eye: albedo varying over the surface, a diffuse term
/// and a broad highlight about a fixed light.
fn shade(p: [f64; 3], n: [f64; 3], eye: [f64; 3]) -> [f64; 3] {
    let unit = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|x| x / l)
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let d = unit([eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]]);
    let light = unit([0.4, 1.0, 0.3]);
    let h = unit([light[0] + d[0], light[1] + d[1], light[2] + d[2]]);
    let diffuse = dot(n, light).max(0.0);
    let spec = dot(n, h).max(0.0).powi(8);
    let albedo = 0.5 + 0.2 * (40.0 * p[0]).sin() * (30.0 * p[1]).cos();
    [albedo * (0.1 + diffuse) + 2.0 * spec, 0.8 * albedo * (0.1 + diffuse) + 2.0 * spec, 0.6 * albedo * (0.1 + diffuse) + 2.0 * spec]
}

/// The mesh's vertex shades interpolated over its triangles, nearest surface per pixel
/// centre, over a smooth background.
fn render(geometry: &SurfaceGeometry, camera: &PinholeCamera, eye: [f64; 3]) -> Vec<[f32; 3]> {
    let (w, h) = (WIDTH_PX, HEIGHT_PX);
    let k = camera.intrinsics;
    let projected: Vec<[f64; 3]> = geometry
        .positions_m
        .iter()
        .map(|p| {
            let c = camera.camera_from_object.apply(*p);
            [k.fx * c[0] / c[2] + k.cx, k.fy * c[1] / c[2] + k.cy, 1.0 / c[2]]
        })
        .collect();
    let colour: Vec<[f64; 3]> = (0..geometry.vertex_count()).map(|v| shade(geometry.positions_m[v], geometry.frames[v].normal, eye)).collect();
    let mut rgb: Vec<[f32; 3]> = (0..w * h).map(|i| [0.2 + 0.1 * (i % w) as f32 / w as f32, 0.25, 0.3 + 0.1 * (i / w) as f32 / h as f32]).collect();
    let mut depth = vec![0f64; w * h];
    for t in &geometry.triangles {
        let [a, b, c] = t.map(|i| projected[i as usize]);
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if !(a[2] > 0.0 && b[2] > 0.0 && c[2] > 0.0 && area.abs() > 1e-12) {
            continue;
        }
        let x0 = a[0].min(b[0]).min(c[0]).ceil().max(0.0) as usize;
        let x1 = a[0].max(b[0]).max(c[0]).floor().min((w - 1) as f64);
        let y0 = a[1].min(b[1]).min(c[1]).ceil().max(0.0) as usize;
        let y1 = a[1].max(b[1]).max(c[1]).floor().min((h - 1) as f64);
        if x1 < 0.0 || y1 < 0.0 {
            continue;
        }
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let (px, py) = (x as f64, y as f64);
                let wa = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
                let wb = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
                let wc = 1.0 - wa - wb;
                if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                    continue;
                }
                let iz = wa * a[2] + wb * b[2] + wc * c[2];
                let i = y * w + x;
                if iz > depth[i] {
                    depth[i] = iz;
                    let [ca, cb, cc] = t.map(|v| colour[v as usize]);
                    rgb[i] = [0, 1, 2].map(|ch| (wa * ca[ch] + wb * cb[ch] + wc * cc[ch]) as f32);
                }
            }
        }
    }
    rgb
}
