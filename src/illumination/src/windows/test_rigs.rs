//! Rigs for the tests: a hand-built one with four camera positions around a 1.22 × 0.91 m
//! screen 1 m from the object, and the twin's rig file.

use super::lit_screen::LitScreen;
use super::occluders::{Occluders, OrientedBox};
use super::plan_rig::{BoardGeometry, CameraPosition, PlanRig};
use super::pose_for_view::PanTiltLimits;
use super::screen_points::ScreenPointsFn;
use super::window::WindowScene;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;
use vilcap_scene::calibration::PanTiltKinematics;
use vilcap_scene::world::{rotation_from_forward_up, BoundingSphere, Intrinsics, ScreenPlane, World};
use vilcap_scene::RigFile;

/// The screen of image-formation.md, its centre 1 m from the origin along +y, facing it.
pub fn screen_plane_1m() -> ScreenPlane {
    ScreenPlane { centre_m: [0.0, 1.0, 0.0], x_axis: [1.0, 0.0, 0.0], y_axis: [0.0, 0.0, 1.0], normal: [0.0, -1.0, 0.0], width_m: 1.22, height_m: 0.91 }
}

/// `s(p)` on that screen: 244 × 182 pixels of 5 mm, row 0 at the top.
pub const PIXEL_M: f64 = 0.005;
pub fn screen_points_1m() -> ScreenPointsFn<impl Fn(u32, u32) -> Option<Point3<f64>>> {
    ScreenPointsFn {
        width_px: 244,
        height_px: 182,
        point: |x, y| Some(Point3::new(-0.61 + (x as f64 + 0.5) * PIXEL_M, 1.0, 0.455 - (y as f64 + 0.5) * PIXEL_M)),
    }
}

pub fn camera_looking_at_origin(name: &str, position_m: [f64; 3], focal_px: f64) -> CameraPosition {
    let forward = -Vector3::from(position_m);
    let r = rotation_from_forward_up([forward.x, forward.y, forward.z], [0.0, 0.0, 1.0]).unwrap();
    CameraPosition {
        name: name.into(),
        world_from_camera: Isometry3::from_parts(Translation3::from(Vector3::from(position_m)), UnitQuaternion::from_rotation_matrix(&r)),
        intrinsics: Intrinsics { fx_px: focal_px, fy_px: focal_px, cx_px: 512.0, cy_px: 384.0 },
        width_px: 1024,
        height_px: 768,
    }
}

/// Front (above the screen), front-right, right and back, each about 1 m from the
/// object and 30° above it (a camera must be above the board's plane to see its tags);
/// the first two windows overlap, so assignment has work to do;
/// ideal kinematics through the object's reference point (the origin), so it stays put
/// and every window is the centred screen's 0.8695 sr; camera bodies occlude.
pub fn four_camera_rig() -> PlanRig {
    let cameras = vec![
        camera_looking_at_origin("front", [0.0, 0.85, 0.52], 800.0),
        camera_looking_at_origin("front-right", [0.6, 0.6, 0.52], 800.0),
        camera_looking_at_origin("right", [0.87, 0.0, 0.5], 800.0),
        camera_looking_at_origin("back", [0.0, -0.87, 0.5], 800.0),
    ];
    let bodies = cameras.iter().map(|c| OrientedBox::placed(c.world_from_camera, [-0.03, -0.03, -0.08], [0.03, 0.03, 0.0])).collect();
    PlanRig {
        kinematics: PanTiltKinematics::ideal(),
        limits: PanTiltLimits { pan_min_rad: -PI, pan_max_rad: PI, tilt_min_rad: -PI / 2.0, tilt_max_rad: PI / 2.0 },
        cameras,
        scene: WindowScene {
            screen: LitScreen::from_planes(&[screen_plane_1m()]).unwrap(),
            occluders: Occluders { rig: bodies, board: vec![] },
            reference_point_board_m: Point3::origin(),
        },
        board: BoardGeometry {
            corners_board_m: [[-0.09, -0.06, 0.0], [0.09, -0.06, 0.0], [0.09, 0.06, 0.0], [-0.09, 0.06, 0.0]].map(Point3::from),
            normal_board: Vector3::z(),
        },
        object_bounds_board: BoundingSphere { centre_m: [0.0; 3], radius_m: 0.04 },
        beam: None,
    }
}

/// Board direction at azimuth and elevation (degrees) about the board's +z.
pub fn view(azimuth_deg: f64, elevation_deg: f64) -> Vector3<f64> {
    let (a, e) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    Vector3::new(a.cos() * e.cos(), a.sin() * e.cos(), e.sin())
}

/// calibration/twin/rig.toml, parsed and resolved (its built-in object; parsing builds
/// the material's albedo table once, most of a second).
pub fn twin_rig() -> (RigFile, World) {
    let text = include_str!("../../../../calibration/twin/rig.toml");
    let rig = RigFile::parse(text, "calibration/twin/rig.toml").unwrap();
    let world = World::resolve(rig.world.as_ref().unwrap(), &rig, None, text, "calibration/twin/rig.toml").unwrap();
    (rig, world)
}
