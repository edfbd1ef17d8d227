//! Headless rendering of an SLF file: each pixel's camera ray meets the mesh (the
//! twin's BVH over the SLF's own geometry), and the pixel shows its triangle's corners'
//! radiance toward the camera blended by the hit's barycentric weights — a vertex
//! field drawn as a GPU would draw it, on the CPU so it runs anywhere (`vilcap render`).

use vilcap_scene::mesh::Mesh;
use vilcap_slf::format::SlfSnapshot;
use vilcap_twin::geometry::{Bvh, Camera};

pub struct SlfImage {
    pub width_px: u32,
    pub height_px: u32,
    /// Linear HDR RGB, row-major, top row first; 0 off the object.
    pub rgb: Vec<[f32; 3]>,
    /// The pixel's ray meets the object.
    pub object: Vec<bool>,
    /// Object pixels none of whose triangle's corners the SLF has data for.
    pub holes: usize,
}

/// A view of the SLF's object: the camera `distance_rel` bounding radii from the
/// object's centre, toward azimuth and elevation (degrees only at the interface) in
/// the object's frame, z up.
pub fn orbit_camera(snapshot: &SlfSnapshot, azimuth_rad: f64, elevation_rad: f64, distance_rel: f64, size_px: u32) -> Result<Camera, String> {
    // The viewer's bounding sphere, so its window and this render frame the object alike.
    let b = vilcap_viewer::Bounds::of(snapshot).ok_or("the SLF has no vertices")?;
    let (centre, radius) = (b.centre_m, b.radius_m);
    let d = [elevation_rad.cos() * azimuth_rad.cos(), elevation_rad.cos() * azimuth_rad.sin(), elevation_rad.sin()];
    let distance_m = distance_rel * radius;
    let eye = std::array::from_fn(|k| centre[k] + distance_m * d[k]);
    let up = if d[2].abs() > 0.99 { [0.0, 1.0, 0.0] } else { [0.0, 0.0, 1.0] };
    // The object's bounding sphere fills the frame with a 10 % margin.
    let fov = 2.0 * (1.1 / distance_rel).clamp(-1.0, 1.0).asin();
    Camera::look_at(size_px, size_px, fov, eye, centre, up).map_err(|e| e.to_string())
}

pub fn render(snapshot: &SlfSnapshot, camera: &Camera) -> Result<SlfImage, String> {
    let g = &snapshot.geometry;
    let mesh = Mesh {
        positions_m: g.positions_m.iter().map(|p| p.map(|x| x as f64)).collect(),
        normals: Some(g.normals.iter().map(|n| n.map(|x| x as f64)).collect()),
        uvs: None,
        triangles: g.triangles.clone(),
    };
    let bvh = Bvh::build(&mesh).map_err(|e| format!("the SLF's mesh: {e}"))?;
    let eye = camera.centre_m();
    let (w, h) = (camera.width_px, camera.height_px);
    let mut cache: Vec<Option<Option<[f64; 3]>>> = vec![None; snapshot.vertex_count()];
    let mut out = SlfImage { width_px: w, height_px: h, rgb: vec![[0.0; 3]; (w * h) as usize], object: vec![false; (w * h) as usize], holes: 0 };
    for row in 0..h {
        for col in 0..w {
            // Pixel centres at integers, as the twin's renderer has them.
            let ray = camera.ray_through_pixel(col as f64, row as f64).map_err(|e| e.to_string())?;
            let Some(hit) = bvh.closest_hit(&ray) else { continue };
            let i = (row * w + col) as usize;
            out.object[i] = true;
            let (mut sum, mut wsum) = ([0.0; 3], 0.0);
            for (v, b) in g.triangles[hit.triangle].iter().zip(hit.barycentric) {
                let radiance = *cache[*v as usize].get_or_insert_with(|| snapshot.radiance(*v as usize, eye));
                if let Some(r) = radiance {
                    for c in 0..3 {
                        sum[c] += b * r[c];
                    }
                    wsum += b;
                }
            }
            if wsum > 0.0 {
                out.rgb[i] = sum.map(|s| (s / wsum) as f32);
            } else {
                out.holes += 1;
            }
        }
    }
    Ok(out)
}
