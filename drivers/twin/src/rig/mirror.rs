//! The mirrored sphere in a camera image. A camera (sub-)cell whose four corner rays
//! all reach the sphere and reflect, unblocked, onto one panel maps to a quadrilateral
//! Q in projector pixel coordinates (corners through the reflection onto the panel's
//! plane, then through the projector's pinhole). The cell's mean radiance is Fresnel ×
//! the area-weighted mean of L_s over Q (exact overlap of Q with every lit pixel
//! square, each overlap mapped back into the image by the cell's homography Q → cell
//! square, so its image area carries the local magnification), so a lit pixel whose
//! image is far smaller than a camera pixel is neither missed nor mislocated: its
//! light lands at the overlap's image centroid. Other cells (the limb, a
//! fold, a blocked corner) are point-sampled at their centre.

use nalgebra::{SMatrix, SVector};

use super::polygon::{area_centroid, clip_to_rect};
use super::radiance::ScreenRadiance;
use super::scene::{sphere_fresnel, PoseScene, PrimaryHit};
use super::vecm::{add_scaled, dot, weight};

/// Where one reflected ray lands: (panel, projector pixel coordinates).
pub(crate) fn reflect_to_projector(scene: &PoseScene, point_m: [f64; 3], normal: [f64; 3], dir: [f64; 3]) -> Option<(usize, [f64; 2], f64)> {
    let cos_i = -dot(dir, normal);
    let r = add_scaled(dir, normal, 2.0 * cos_i);
    let origin = add_scaled(point_m, normal, 1e-12);
    let (panel, t, _) = super::screen::hit_screen(&scene.world.screen.panels, origin, r)?;
    if scene.blocked(origin, r, t) {
        return None;
    }
    let s = add_scaled(origin, r, t);
    let uv = scene.world.projector.pinhole.project(s)?;
    Some((panel, uv, cos_i))
}

/// A mirror cell's precomputed map (frame-independent).
#[derive(Debug, Clone, Copy)]
pub(crate) enum MirrorTerm {
    Quad { panel: u8, quad_px: [[f64; 2]; 4], fresnel: [f64; 3], cam_from_proj: [[f64; 3]; 3] },
    Point { pixel: Option<u32>, fresnel: [f64; 3] },
    /// The reflection leaves the rig: Fresnel × the room's radiance (room.rs).
    Room { fresnel: [f64; 3] },
}

/// Homography taking `src[i]` to `dst[i]` (4 points; `None` if degenerate).
pub(crate) fn homography(src: &[[f64; 2]; 4], dst: &[[f64; 2]; 4]) -> Option<[[f64; 3]; 3]> {
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SVector::<f64, 8>::zeros();
    for i in 0..4 {
        let ([x, y], [u, v]) = (src[i], dst[i]);
        a.set_row(2 * i, &nalgebra::RowSVector::<f64, 8>::from_row_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y]));
        a.set_row(2 * i + 1, &nalgebra::RowSVector::<f64, 8>::from_row_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y]));
        b[2 * i] = u;
        b[2 * i + 1] = v;
    }
    let h = a.lu().solve(&b)?;
    Some([[h[0], h[1], h[2]], [h[3], h[4], h[5]], [h[6], h[7], 1.0]])
}

pub(crate) fn apply_h(h: &[[f64; 3]; 3], p: [f64; 2]) -> [f64; 2] {
    let w = h[2][0] * p[0] + h[2][1] * p[1] + h[2][2];
    [(h[0][0] * p[0] + h[0][1] * p[1] + h[0][2]) / w, (h[1][0] * p[0] + h[1][1] * p[1] + h[1][2]) / w]
}

fn pixel_of(screen_w: u32, screen_h: u32, panel: usize, uv: [f64; 2], footprints: &super::screen::ScreenFootprints) -> Option<u32> {
    let (x, y) = (uv[0].round(), uv[1].round());
    if !(x >= 0.0 && y >= 0.0 && x < screen_w as f64 && y < screen_h as f64) {
        return None;
    }
    let (x, y) = (x as u32, y as u32);
    footprints.at(x, y).filter(|f| f.panel as usize == panel).map(|_| y * screen_w + x)
}

/// The term for the camera cell [x0, x1] × [y0, y1] whose centre ray hit the sphere.
pub(crate) fn mirror_term(scene: &PoseScene, cam: &crate::geometry::Camera, cell: [f64; 4], footprints: &super::screen::ScreenFootprints, centre: (&[f64; 3], &[f64; 3], &[f64; 3])) -> MirrorTerm {
    let sphere = scene.world.mirror_sphere.as_ref().expect("a sphere hit implies a sphere");
    let (w, h) = (footprints.width_px, footprints.height_px);
    let (point_m, normal, dir) = centre;
    let centre_hit = reflect_to_projector(scene, *point_m, *normal, *dir);
    let Some((panel, uv_c, cos_c)) = centre_hit else {
        let cos_i = -dot(*dir, *normal);
        let r = add_scaled(*dir, *normal, 2.0 * cos_i);
        if scene.world.light_paths.room.is_some() && super::room::reflection_sees_room(scene, add_scaled(*point_m, *normal, 1e-12), r) {
            return MirrorTerm::Room { fresnel: sphere_fresnel(sphere, cos_i) };
        }
        return MirrorTerm::Point { pixel: None, fresnel: [0.0; 3] };
    };
    let fresnel = sphere_fresnel(sphere, cos_c);
    let point = MirrorTerm::Point { pixel: pixel_of(w, h, panel, uv_c, footprints), fresnel };
    let [x0, y0, x1, y1] = cell;
    let corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    let mut quad = [[0.0; 2]; 4];
    for (k, c) in corners.iter().enumerate() {
        let Ok(ray) = cam.ray_through_pixel(c[0], c[1]) else { return point };
        let PrimaryHit::Sphere { point_m, normal, dir } = scene.primary(ray.origin_m, ray.dir) else { return point };
        match reflect_to_projector(scene, point_m, normal, dir) {
            Some((p, uv, _)) if p == panel => quad[k] = uv,
            _ => return point,
        }
    }
    // The quad must be convex and not folded (true away from the limb).
    let (area, _) = area_centroid(&quad);
    let cross_sign = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
    let signs: Vec<f64> = (0..4).map(|k| cross_sign(quad[k], quad[(k + 1) % 4], quad[(k + 2) % 4])).collect();
    if !(area.abs() > 0.0) || !(signs.iter().all(|s| *s > 0.0) || signs.iter().all(|s| *s < 0.0)) {
        return point;
    }
    match homography(&quad, &corners) {
        Some(hm) => MirrorTerm::Quad { panel: panel as u8, quad_px: quad, fresnel, cam_from_proj: hm },
        None => point,
    }
}

/// Radiance-times-area of a cell (cell area normalised to 1) and where its light
/// lands in the image (`None`: the cell's centre).
pub(crate) fn integrate(term: &MirrorTerm, screen: &ScreenRadiance, room: [f64; 3]) -> ([f64; 3], Option<[f64; 2]>) {
    match term {
        MirrorTerm::Room { fresnel } => ([0, 1, 2].map(|c| fresnel[c] * room[c]), None),
        MirrorTerm::Point { pixel, fresnel } => match pixel {
            Some(i) => {
                let l = screen.radiance_rel[*i as usize];
                ([0, 1, 2].map(|c| fresnel[c] * l[c]), None)
            }
            None => ([0.0; 3], None),
        },
        MirrorTerm::Quad { panel, quad_px, fresnel, cam_from_proj } => {
            let (w, h) = (screen.width_px() as i64, screen.height_px() as i64);
            let lo = [0, 1].map(|k| quad_px.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min));
            let hi = [0, 1].map(|k| quad_px.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max));
            let (i0, i1) = (((lo[0] + 0.5).floor() as i64).max(0), ((hi[0] + 0.5).floor() as i64).min(w - 1));
            let (j0, j1) = (((lo[1] + 0.5).floor() as i64).max(0), ((hi[1] + 0.5).floor() as i64).min(h - 1));
            // Each overlap polygon is mapped into the image by the cell's homography:
            // its image area (camera px²) carries the local magnification, its image
            // centroid the sub-pixel position.
            let cell = quad_px.map(|p| apply_h(cam_from_proj, p));
            let cell_area = area_centroid(&cell).0.abs();
            let mut sum = [0.0; 3];
            let (mut m1, mut wsum) = ([0.0; 2], 0.0);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let idx = (j * w + i) as usize;
                    let l = screen.radiance_rel[idx];
                    if weight(l) == 0.0 || screen.footprints.pixels[idx].is_none_or(|f| f.panel != *panel) {
                        continue;
                    }
                    let (x, y) = (i as f64, j as f64);
                    let clipped = clip_to_rect(quad_px, [x - 0.5, y - 0.5], [x + 0.5, y + 0.5]);
                    if clipped.len() < 3 {
                        continue;
                    }
                    let image: Vec<[f64; 2]> = clipped.iter().map(|p| apply_h(cam_from_proj, *p)).collect();
                    let (a, c) = area_centroid(&image);
                    let (a, Some(c)) = (a.abs(), c) else { continue };
                    for k in 0..3 {
                        sum[k] += l[k] * a;
                    }
                    let wl = weight(l) * a;
                    m1[0] += wl * c[0];
                    m1[1] += wl * c[1];
                    wsum += wl;
                }
            }
            if !(wsum > 0.0 && cell_area > 0.0) {
                return ([0.0; 3], None);
            }
            let value = [0, 1, 2].map(|k| fresnel[k] * sum[k] / cell_area);
            (value, Some([m1[0] / wsum, m1[1] / wsum]))
        }
    }
}

