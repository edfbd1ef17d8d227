//! `room_rel_error`: the room's light on a Lambertian plate (ρ = 1) lit by a uniform
//! screen, nothing else in its hemisphere. The room's part of the plate's radiance (a
//! render with the room less one without) must be `L_room · (1 − F)`, with `F` the
//! screen's share of the plate's cosine-weighted hemisphere, `E/(π L)` from the
//! closed-form point-to-polygon irradiance (form_factor.rs), and `L_room` the
//! integrating-sphere radiance written here from the screen's pixel areas. (Nothing
//! blocks the plate's room, so this measures the room's radiance, the lit screen's
//! share and the quadrature over an open hemisphere; the quadrature's error at the
//! edge of something blocking the room is not in it.)

use super::form_factor::{panel_corners, plate, polygon_irradiance};
use super::pose;
use crate::rig::error::RigError;
use crate::rig::prepared::PreparedRig;
use crate::rig::render::RigRenderOptions;
use crate::rig::vecm::{add_scaled, dot, inv_point, point, sub, vector};
use crate::rig::world::{RigObject, RigSurface, RigWorld, RoomBounce};

pub const ROOM_BOUND_REL: f64 = 0.01;
/// A lab draped in black, its walls lit once and once more (path depth 3).
const ROOM: RoomBounce = RoomBounce { reflectance_rel: 0.05, area_m2: 72.0 };
const PATH_DEPTH: u32 = 3;

#[derive(Debug, Clone, PartialEq)]
pub struct RoomCheck {
    /// Worst |rendered − analytic| / analytic of the room's part over the plate's pixels.
    pub room_rel_error: f64,
    /// The room's share of the plate's light (mean over its pixels).
    pub room_share: f64,
    /// A camera pixel that sees past the rig shows `L_room` (relative error).
    pub background_rel_error: f64,
    pub pixels: usize,
    pub background_pixels: usize,
}

pub fn room_check(options: &RigRenderOptions) -> Result<RoomCheck, RigError> {
    let mut world = RigWorld::bare();
    world.projector.body = None;
    world.object = Some(RigObject { mesh: plate(0.03), surface: RigSurface::Lambertian { albedo_rel: [1.0; 3] }, reference_point_board_m: [0.0; 3] });
    // Wide enough that the plate's edge and the room past it are both in view.
    let mut cam = RigWorld::default_camera("room", 48, 36, 0.08, [0.3, 0.9, -0.2])?;
    cam.body = None;
    world.cameras = vec![cam];
    let dark = PreparedRig::new(world.clone())?;
    world.light_paths.room = Some(ROOM);
    world.light_paths.path_depth = PATH_DEPTH;
    let lit = PreparedRig::new(world)?;
    let world_from_board = pose(25f64.to_radians(), 15f64.to_radians(), [0.0, 0.0, 0.0]);
    let screen = lit.intended_radiance(vec![[1.0; 3]; lit.footprints().pixels.len()])?;
    let with_room = lit.render(0, &world_from_board, &screen, options)?;
    let without = dark.render(0, &world_from_board, &screen, options)?;

    // L_room = ρ Σ_p L A_p / A · (1 + ρ + … + ρ^(depth − 2)), with L = 1.
    let area_m2: f64 = lit.footprints().pixels.iter().flatten().map(|f| f.area_m2).sum();
    let series: f64 = (0..PATH_DEPTH - 1).map(|k| ROOM.reflectance_rel.powi(k as i32)).sum();
    let room_radiance = ROOM.reflectance_rel * area_m2 / ROOM.area_m2 * series;

    let corners = panel_corners(&lit.world().screen.panels[0]);
    let n = vector(&world_from_board, [0.0, 1.0, 0.0]);
    let p0 = point(&world_from_board, [0.0; 3]);
    let cam = &lit.world().cameras[0].pinhole;
    let (mut worst, mut share, mut count) = (0.0f64, 0.0, 0usize);
    let (mut background, mut background_pixels) = (0.0f64, 0usize);
    for y in 0..cam.height_px {
        for x in 0..cam.width_px {
            let i = (y * cam.width_px + x) as usize;
            let ray = cam.ray_through_pixel(x as f64, y as f64)?;
            let t = dot(sub(p0, ray.origin_m), n) / dot(ray.dir, n);
            let hit = add_scaled(ray.origin_m, ray.dir, t);
            let local = inv_point(&world_from_board, hit);
            let (got, total) = (with_room.radiance_rel[i][1] - without.radiance_rel[i][1], with_room.radiance_rel[i][1]);
            if local[0].abs() <= 0.029 && local[2].abs() <= 0.029 {
                let screen_share = polygon_irradiance(hit, n, &corners, 1.0) / std::f64::consts::PI;
                let expected = room_radiance * (1.0 - screen_share);
                worst = worst.max((got - expected).abs() / expected);
                share += got / total;
                count += 1;
            } else if !(t > 0.0 && local[0].abs() <= 0.031 && local[2].abs() <= 0.031) && without.radiance_rel[i][1] == 0.0 {
                // Past the plate (well clear of its edge) and not on the screen: the room.
                background = background.max((total - room_radiance).abs() / room_radiance);
                background_pixels += 1;
            }
        }
    }
    if count == 0 {
        return Err(crate::rig::error::invalid("room_check", 0, "the plate is not in the camera's view"));
    }
    Ok(RoomCheck { room_rel_error: worst, room_share: share / count as f64, background_rel_error: background, pixels: count, background_pixels })
}
