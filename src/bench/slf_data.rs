//! Test data for the SLF core from the twin: the object (the built-in bumpy sphere,
//! Lambert + GGX) under a real probe (Debian blender-data's CC0 `courtyard.exr`, read
//! through the project's convention: Blender's images are flipped left-right) fixed to
//! the object, rendered as ground truth at views spread over the upper hemisphere, and
//! sampled at the mesh's vertices with the twin's real visibility (a vertex counts as
//! seen when it faces the camera and the camera's ray reaches it first).
//!
//! Rows of a data matrix are (vertex, channel); columns are views.

use nalgebra::DMatrix;
use std::path::Path;
use vilcap_scene::material::Material;
use vilcap_scene::mesh::builtin::default_object;
use vilcap_scene::probe::{read_probe_exr_sanitized, EnvRotation, LatLongProbe};
use vilcap_twin::geometry::{Bvh, Camera, Ray};
use vilcap_twin::ground_truth::{render_ground_truth_with_bvh, Image, RenderMode, RenderOptions, Surface};

/// The probe the issue names; installed by scripts/setup.sh.
pub const PROBE_PATH: &str = "/usr/share/blender/datafiles/studiolights/world/courtyard.exr";
/// Camera distance from the object's centre, metres (the object's radius is 40 mm).
const VIEW_DISTANCE_M: f64 = 0.22;
const VIEW_FOV_RAD: f64 = 0.5;

pub struct ViewData {
    /// Radiance per (vertex, channel) row and view column.
    pub radiance: DMatrix<f64>,
    /// Whether each vertex (row triple) is seen in each view.
    pub seen: DMatrix<bool>,
    pub vertex_count: usize,
    /// Per view, its object pixels: where each camera ray first meets the mesh, and the
    /// ground truth there (the held-out error is over these).
    pub pixels: Vec<Vec<ObjectPixel>>,
}

/// An object pixel: the triangle its centre's ray meets first, the corners' weights
/// there, and the ground-truth radiance.
#[derive(Debug, Clone, Copy)]
pub struct ObjectPixel {
    pub corners: [u32; 3],
    pub barycentric: [f64; 3],
    pub rgb: [f64; 3],
}

/// The probe, and how many of its texels were negative or not finite and set to 0
/// (Blender's courtyard has a few slightly negative texels from its compression).
pub fn load_probe() -> Result<(LatLongProbe, usize), String> {
    let path = Path::new(PROBE_PATH);
    let (probe, report) = read_probe_exr_sanitized(path).map_err(|e| format!("{e} (the SLF figures need Debian's blender-data: run scripts/setup.sh)"))?;
    Ok((probe.flipped_u(), report.bad_count()))
}

/// `count` directions over the upper hemisphere from `min_elevation_rad` up, on a
/// Fibonacci spiral (nearly even spacing, no pole cluster).
pub fn hemisphere_views(count: usize, min_elevation_rad: f64, phase: f64) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let z_min = min_elevation_rad.sin();
    (0..count)
        .map(|i| {
            let z = z_min + (1.0 - z_min) * (i as f64 + 0.5) / count as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64 + phase;
            [r * phi.cos(), r * phi.sin(), z]
        })
        .collect()
}

/// The camera's centre for a view direction (the object's frame).
pub fn eye_for(direction: [f64; 3]) -> [f64; 3] {
    direction.map(|d| d * VIEW_DISTANCE_M)
}

fn camera_for(direction: [f64; 3], size_px: u32) -> Result<Camera, String> {
    let eye = eye_for(direction);
    let up = if direction[2].abs() > 0.99 { [0.0, 1.0, 0.0] } else { [0.0, 0.0, 1.0] };
    Camera::look_at(size_px, size_px, VIEW_FOV_RAD, eye, [0.0; 3], up).map_err(|e| e.to_string())
}

fn bilinear(image: &Image, x: f64, y: f64) -> Option<[f64; 3]> {
    let (x0, y0) = (x.floor(), y.floor());
    if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= image.width as f64 || y0 + 1.0 >= image.height as f64 {
        return None;
    }
    let (fx, fy) = (x - x0, y - y0);
    let mut out = [0.0; 3];
    for (dx, dy, w) in [(0, 0, (1.0 - fx) * (1.0 - fy)), (1, 0, fx * (1.0 - fy)), (0, 1, (1.0 - fx) * fy), (1, 1, fx * fy)] {
        let i = ((y0 as usize + dy) * image.width as usize) + x0 as usize + dx;
        // A sample touching the background would mix in black: not a sample of the object.
        if !image.object_mask[i] {
            return None;
        }
        for (o, v) in out.iter_mut().zip(image.rgb[i]) {
            *o += w * v;
        }
    }
    Some(out)
}

/// Ground-truth renders at `views`, sampled at every vertex.
pub fn render_views(views: &[[f64; 3]], size_px: u32, alpha: f64, probe: &LatLongProbe) -> Result<ViewData, String> {
    let mesh = default_object();
    let bvh = Bvh::build(&mesh).map_err(|e| e.to_string())?;
    let material = Material::new([0.55, 0.42, 0.30], [0.04; 3], alpha).map_err(|e| e.to_string())?;
    let env = EnvRotation::spin(0.0).map_err(|e| e.to_string())?;
    let options = RenderOptions { mode: RenderMode::Preview, ..RenderOptions::default() };
    let normals = mesh.normals.clone().ok_or("the built-in object has no normals")?;
    let n = mesh.positions_m.len();
    let mut radiance = DMatrix::zeros(3 * n, views.len());
    let mut seen = DMatrix::from_element(3 * n, views.len(), false);
    let mut pixels = Vec::with_capacity(views.len());
    for (j, dir) in views.iter().enumerate() {
        let camera = camera_for(*dir, size_px)?;
        let image = render_ground_truth_with_bvh(&bvh, Surface::Material(&material), probe, &env, &camera, &options, None).map_err(|e| e.to_string())?;
        pixels.push(object_pixels(&image, &camera, &bvh, &mesh.triangles)?);
        let eye = camera.centre_m();
        for (v, p) in mesh.positions_m.iter().enumerate() {
            let to = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
            let dist = (to[0] * to[0] + to[1] * to[1] + to[2] * to[2]).sqrt();
            let facing = -(to[0] * normals[v][0] + to[1] * normals[v][1] + to[2] * normals[v][2]) / dist > 0.05;
            if !facing {
                continue;
            }
            let ray = Ray::new(eye, to.map(|t| t / dist)).map_err(|e| e.to_string())?;
            let first = bvh.closest_hit(&ray).map(|h| h.t_m).unwrap_or(f64::INFINITY);
            if first < dist - 1e-4 {
                continue;
            }
            let Some(px) = camera.project(*p) else { continue };
            let Some(rgb) = bilinear(&image, px[0], px[1]) else { continue };
            for c in 0..3 {
                radiance[(3 * v + c, j)] = rgb[c];
                seen[(3 * v + c, j)] = true;
            }
        }
    }
    Ok(ViewData { radiance, seen, vertex_count: n, pixels })
}

fn object_pixels(image: &Image, camera: &Camera, bvh: &Bvh, triangles: &[[u32; 3]]) -> Result<Vec<ObjectPixel>, String> {
    let mut out = Vec::new();
    for row in 0..image.height as usize {
        for col in 0..image.width as usize {
            let i = row * image.width as usize + col;
            if !image.object_mask[i] {
                continue;
            }
            // Pixel centres at integers, as the renderer has them.
            let ray = camera.ray_through_pixel(col as f64, row as f64).map_err(|e| e.to_string())?;
            let Some(hit) = bvh.closest_hit(&ray) else { continue };
            out.push(ObjectPixel { corners: triangles[hit.triangle], barycentric: hit.barycentric, rgb: image.rgb[i] });
        }
    }
    Ok(out)
}

/// The vertices seen in every one of `views` (indices into the data's columns), as a
/// complete matrix: rows are those vertices' channels, columns those views. No vertex
/// is seen in every view of a whole hemisphere (each is at a silhouette from some
/// side), so callers pass a cap of views around the vertices they want.
pub fn complete_rows(data: &ViewData, views: &[usize]) -> (DMatrix<f64>, Vec<usize>) {
    let vertices: Vec<usize> = (0..data.vertex_count).filter(|v| views.iter().all(|j| data.seen[(3 * v, *j)])).collect();
    let mut a = DMatrix::zeros(3 * vertices.len(), views.len());
    for (r, v) in vertices.iter().enumerate() {
        for c in 0..3 {
            for (k, j) in views.iter().enumerate() {
                a[(3 * r + c, k)] = data.radiance[(3 * v + c, *j)];
            }
        }
    }
    (a, vertices)
}
