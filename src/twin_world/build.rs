//! `RigWorld` from a rig file's resolved `[world]` (the module doc says how each part
//! maps and what is refused).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use vilcap_scene::calibration::{ProjectorResponse, DRIVE_LEVELS, PROJECTOR_RESPONSE_FORMAT_VERSION};
use vilcap_scene::rig::RigFile;
use vilcap_scene::world::{rotation_from_forward_up, ScreenShape, World};
use vilcap_twin::geometry::Camera;
use vilcap_twin::rig::{
    BoardPlane,
    BoxOccluder, Flare, LightPaths, ProjectorConfig, RigCamera, RigError, RigObject, RigSurface, RigWorld, RoomBounce, ScreenConfig, ScreenPanel,
    ScreenReflectance, Spreading, MAX_PATH_DEPTH,
};

/// Why a rig's world cannot be rendered by the twin.
#[derive(Debug, thiserror::Error)]
pub enum TwinWorldError {
    /// The rig file asks for light (or a part) the renderer does not model yet.
    #[error("rig {rig}: {field}: {reason}")]
    NotModelled { rig: String, field: String, reason: String },
    /// A value the rig file's checks let through but the renderer cannot use.
    #[error("rig {rig}: {field}: {reason}")]
    Invalid { rig: String, field: String, reason: String },
    /// The rig has no `[world]`: the plain simulator is the only one it can run on.
    #[error("rig {rig} has no [world] section: the twin has nothing to render (use the plain simulator)")]
    NoWorld { rig: String },
    #[error("rig {rig}: the twin's renderer refused the world: {source}")]
    Renderer { rig: String, source: RigError },
}

/// The renderer's world for `rig` and its resolved `world`, with the projector at
/// 1/`projector_decimation` of its resolution in each axis (1: full; it must divide
/// both the width and the height).
pub fn rig_world(rig: &RigFile, world: &World, projector_decimation: u32) -> Result<RigWorld, TwinWorldError> {
    let name = rig.name.clone();
    let not_modelled = |field: &str, reason: &str| TwinWorldError::NotModelled { rig: name.clone(), field: field.into(), reason: reason.into() };
    let invalid = |field: &str, reason: String| TwinWorldError::Invalid { rig: name.clone(), field: field.into(), reason };
    let spec = &world.spec;

    let lp = &spec.light_paths;
    if lp.object_interreflection {
        return Err(not_modelled(
            "world.light_paths.object_interreflection",
            "the twin renders the screen's light, a corner screen's walls lighting each other, the room's light and the board's bounce, not the object lighting itself; set it to false",
        ));
    }
    if !(1..=MAX_PATH_DEPTH).contains(&lp.path_depth) {
        return Err(invalid("world.light_paths.path_depth", format!("{}: the twin renders paths of 1 ..= {MAX_PATH_DEPTH} reflections", lp.path_depth)));
    }
    let corner = spec.screen.shape() == ScreenShape::Corner;
    if corner && lp.corner_interreflection && lp.path_depth < 2 {
        return Err(invalid(
            "world.light_paths.path_depth",
            "1 with corner_interreflection on: one wall lighting the other is a path of depth 2 (set path_depth ≥ 2, or corner_interreflection = false)".into(),
        ));
    }
    if lp.board_bounce && lp.path_depth < 2 {
        return Err(invalid("world.light_paths.path_depth", "1 with board_bounce on: screen → board → object is a path of depth 2 (set path_depth ≥ 2, or board_bounce = false)".into()));
    }
    if lp.room_bounce && lp.path_depth < 2 {
        return Err(invalid("world.light_paths.path_depth", "1 with room_bounce on: light off the room is a path of depth 2 (set path_depth ≥ 2, or room_bounce = false)".into()));
    }
    if spec.sphere.is_some() {
        return Err(not_modelled("world.sphere", "the twin's renderer holds a mirror sphere fixed in the rig frame; one on the board is not modelled yet"));
    }

    // Screen: the mean reflectance here, its per-channel ratio folded into M below.
    let planes = spec.screen.planes();
    if planes.is_empty() {
        return Err(invalid("world.screen.normal", "is parallel to `up`: the screen has no orientation".into()));
    }
    let panels = planes
        .iter()
        .map(|p| ScreenPanel { world_from_panel: frame(p.centre_m, p.x_axis, p.y_axis, p.normal), width_m: p.width_m, height_m: p.height_m })
        .collect();
    let rho = spec.screen.reflectance_fraction;
    let rho_mean = (rho[0] + rho[1] + rho[2]) / 3.0;
    if rho_mean.is_nan() || rho_mean <= 0.0 {
        return Err(invalid("world.screen.reflectance_fraction", format!("{rho:?} reflects nothing: the screen shows no light")));
    }
    let screen = ScreenConfig {
        panels,
        reflectance: ScreenReflectance {
            mean_rel: rho_mean,
            channel_ratio_rel: rho.map(|r| r / rho_mean),
            texture_amplitude_rel: spec.screen.texture_amplitude_fraction,
            fine_cell_m: spec.screen.texture_scale_m,
            coarse_cell_m: 7.0 * spec.screen.texture_scale_m,
            seed: ScreenReflectance::default().seed,
        },
        spreading: Spreading { enabled: lp.screen_spreading, fraction_rel: Spreading::default().fraction_rel, sigma_m: spec.screen.spreading_width_m },
    };

    // Projector, decimated: each coarse pixel covers a d × d block of real ones, so in
    // the rig file's convention (centres at integer + ½) coordinates divide by d; the
    // renderer's centres are at integers (−½).
    let p = &spec.projector;
    let (w, h) = (rig.projector.width_px, rig.projector.height_px);
    let d = projector_decimation.max(1);
    if w % d != 0 || h % d != 0 {
        return Err(invalid("projector.width_px", format!("{w} × {h} px does not divide by the decimation {d}")));
    }
    let k = p.intrinsics(w, h).ok_or_else(|| invalid("world.projector.throw_ratio_rel", "the projector's intrinsics are missing".into()))?;
    let world_from_projector =
        p.world_from_projector().ok_or_else(|| invalid("world.projector.forward", "the projector's pose is missing or degenerate".into()))?;
    let df = d as f64;
    let pinhole = Camera::new(w / d, h / d, k.fx_px / df, k.fy_px / df, k.cx_px / df - 0.5, k.cy_px / df - 0.5, world_from_projector)
        .map_err(|e| invalid("world.projector", e.to_string()))?;
    let table: Vec<f64> = (0..DRIVE_LEVELS).map(|i| p.response(i as f64 / (DRIVE_LEVELS - 1) as f64)).collect();
    let response = ProjectorResponse { format_version: PROJECTOR_RESPONSE_FORMAT_VERSION, red_rel: table.clone(), green_rel: table.clone(), blue_rel: table };
    let mixing_camera_from_projector: [[f64; 3]; 3] = std::array::from_fn(|r| p.mixing_rel[r].map(|m| m * rho[r] / rho_mean));
    let projector = ProjectorConfig {
        pinhole,
        response,
        mixing_camera_from_projector,
        black_leak_rel: [p.black_level_fraction; 3],
        black_enabled: lp.black_level,
        flare: Flare { enabled: lp.flare, fraction_rel: p.flare_fraction },
        body: body_box(&world_from_projector, p.body_box_min_m, p.body_box_max_m),
        // The frame code's cells: `TwinRenderer::new` adds them with the card (code_light.rs).
        intercepted: Vec::new(),
    };

    let mut cameras = Vec::with_capacity(rig.cameras.len());
    for (i, c) in rig.cameras.iter().enumerate() {
        let optics = spec.cameras.get(&c.name).ok_or_else(|| invalid(&format!("world.cameras.{}", c.name), "the camera has no optics".into()))?;
        let rotation = rotation_from_forward_up(c.forward, optics.up)
            .ok_or_else(|| invalid(&format!("cameras[{i}].forward"), "is zero or parallel to the optics' `up`".into()))?;
        let world_from_camera = Isometry3::from_parts(Translation3::from(Vector3::from(c.position_m)), UnitQuaternion::from_rotation_matrix(&rotation));
        let k = optics.intrinsics(c.width_px, c.height_px);
        let pinhole = Camera::new(c.width_px, c.height_px, k.fx_px, k.fy_px, k.cx_px - 0.5, k.cy_px - 0.5, world_from_camera)
            .map_err(|e| invalid(&format!("world.cameras.{}", c.name), e.to_string()))?;
        cameras.push(RigCamera { name: c.name.clone(), pinhole, body: body_box(&world_from_camera, optics.body_box_min_m, optics.body_box_max_m) });
    }

    let object = RigObject {
        mesh: world.object_mesh.clone(),
        surface: RigSurface::Material(Arc::new(world.object_material)),
        reference_point_board_m: world.object_bounds.centre_m,
    };
    let rig_world = RigWorld {
        screen,
        projector,
        cameras,
        object: Some(object),
        mirror_sphere: None,
        // The tracking board: a Lambertian plate of the tag grid plus its margin, printed.
        board: Some({
            let [half_width_m, half_height_m] = spec.board.half_extents_m();
            let print = super::board_print::board_print(&spec.board).map_err(|e| invalid("world.board", e))?;
            BoardPlane { board_from_plane: spec.board.board_from_grid(), half_width_m, half_height_m, print: vilcap_twin::rig::BoardPrint::Tags(print) }
        }),
        // On a flat screen corner_interreflection means nothing.
        light_paths: LightPaths {
            corner_interreflection: corner && lp.corner_interreflection,
            room: lp.room_bounce.then_some(RoomBounce { reflectance_rel: lp.room_reflectance_fraction, area_m2: lp.room_area_m2 }),
            board_bounce: lp.board_bounce,
            path_depth: lp.path_depth,
            ..LightPaths::default()
        },
        camera_from_probe: spec.camera_from_probe_rel,
    };
    rig_world.validate().map_err(|source| TwinWorldError::Renderer { rig: name.clone(), source })?;
    Ok(rig_world)
}

/// A frame with the given axes (columns of the rotation) at `origin`.
fn frame(origin: [f64; 3], x: [f64; 3], y: [f64; 3], z: [f64; 3]) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[Vector3::from(x), Vector3::from(y), Vector3::from(z)]));
    Isometry3::from_parts(Translation3::from(Vector3::from(origin)), UnitQuaternion::from_rotation_matrix(&r))
}

/// A body box given by its corners in the device's own frame; none if it is empty.
fn body_box(world_from_device: &Isometry3<f64>, min_m: [f64; 3], max_m: [f64; 3]) -> Option<BoxOccluder> {
    let half_extents_m: [f64; 3] = std::array::from_fn(|k| (max_m[k] - min_m[k]) / 2.0);
    if !half_extents_m.iter().all(|h| *h > 0.0) {
        return None;
    }
    let centre = Vector3::from(std::array::from_fn::<f64, 3, _>(|k| (max_m[k] + min_m[k]) / 2.0));
    let device_from_box = Isometry3::from_parts(Translation3::from(centre), UnitQuaternion::identity());
    Some(BoxOccluder { world_from_box: world_from_device * device_from_box, half_extents_m })
}
