//! `form_factor_rel_error`: a Lambertian plate (ρ = 1) lit by a uniform screen must show
//! L_o = E/π, with E from the closed-form point-to-polygon formula (Lambert):
//!
//! ```text
//! E(x) = L/2 · |Σ_i γ_i · n · (R_i × R_{i+1}) / |R_i × R_{i+1}||,   R_i = V_i − x,
//! γ_i = angle between R_i and R_{i+1}
//! ```
//!
//! written here from the panel's corners, independently of the renderer.


use vilcap_scene::mesh::Mesh;

use super::pose;
use crate::rig::error::RigError;
use crate::rig::prepared::PreparedRig;
use crate::rig::render::RigRenderOptions;
use crate::rig::vecm::{add_scaled, cross, dot, norm, point, sub, vector};
use crate::rig::world::{RigObject, RigSurface, RigWorld};

pub const FORM_FACTOR_BOUND_REL: f64 = 0.003;

#[derive(Debug, Clone, PartialEq)]
pub struct FormFactorCheck {
    /// Worst |rendered − analytic| / analytic over the plate's pixels.
    pub form_factor_rel_error: f64,
    pub pixels: usize,
    pub bound_rel: f64,
}

/// E at `x` (normal `n`) from a polygon of uniform radiance `l` wholly above the horizon.
pub fn polygon_irradiance(x: [f64; 3], n: [f64; 3], vertices: &[[f64; 3]], l: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..vertices.len() {
        let (a, b) = (sub(vertices[i], x), sub(vertices[(i + 1) % vertices.len()], x));
        let c = cross(a, b);
        let gamma = (dot(a, b) / (norm(a) * norm(b))).clamp(-1.0, 1.0).acos();
        sum += gamma * dot(n, c) / norm(c);
    }
    0.5 * l * sum.abs()
}

/// A panel's four corners in `W`.
pub(super) fn panel_corners(panel: &crate::rig::world::ScreenPanel) -> Vec<[f64; 3]> {
    let (hw, hh) = (0.5 * panel.width_m, 0.5 * panel.height_m);
    [[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]].iter().map(|q| point(&panel.world_from_panel, [q[0], q[1], 0.0])).collect()
}

pub(super) fn plate(half_m: f64) -> Mesh {
    let h = half_m;
    Mesh {
        positions_m: vec![[-h, 0.0, -h], [-h, 0.0, h], [h, 0.0, h], [h, 0.0, -h]],
        normals: Some(vec![[0.0, 1.0, 0.0]; 4]),
        uvs: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    }
}

pub fn form_factor_check() -> Result<FormFactorCheck, RigError> {
    let mut world = RigWorld::bare();
    world.object = Some(RigObject { mesh: plate(0.03), surface: RigSurface::Lambertian { albedo_rel: [1.0; 3] }, reference_point_board_m: [0.0; 3] });
    let mut cam = RigWorld::default_camera("ff", 40, 30, 0.04, [0.3, 0.9, -0.2])?;
    cam.body = None;
    world.cameras = vec![cam];
    let rig = PreparedRig::new(world)?;
    let world_from_board = pose(25f64.to_radians(), 15f64.to_radians(), [0.0, 0.0, 0.0]);
    let screen = rig.intended_radiance(vec![[1.0; 3]; rig.footprints().pixels.len()])?;
    let image = rig.render(0, &world_from_board, &screen, &RigRenderOptions::default())?;
    let corners = panel_corners(&rig.world().screen.panels[0]);
    let n = vector(&world_from_board, [0.0, 1.0, 0.0]);
    let p0 = point(&world_from_board, [0.0; 3]);
    let cam = &rig.world().cameras[0].pinhole;
    let (mut worst, mut count) = (0.0f64, 0usize);
    for y in 0..cam.height_px {
        for x in 0..cam.width_px {
            let ray = cam.ray_through_pixel(x as f64, y as f64)?;
            let t = dot(sub(p0, ray.origin_m), n) / dot(ray.dir, n);
            let hit = add_scaled(ray.origin_m, ray.dir, t);
            let local = crate::rig::vecm::inv_point(&world_from_board, hit);
            if local[0].abs() > 0.029 || local[2].abs() > 0.029 {
                continue;
            }
            let expected = polygon_irradiance(hit, n, &corners, 1.0) / std::f64::consts::PI;
            let got = image.radiance_rel[(y * cam.width_px + x) as usize][1];
            worst = worst.max((got - expected).abs() / expected);
            count += 1;
        }
    }
    Ok(FormFactorCheck { form_factor_rel_error: worst, pixels: count, bound_rel: FORM_FACTOR_BOUND_REL })
}
