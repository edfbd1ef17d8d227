//! What plan generation needs to know about a rig, in small parts: the unit's
//! kinematics and limits, the camera positions (pose and pinhole), the lit screen and
//! occluders, the board's tags, the object's bounds and the projector's beam. Build it
//! by hand (a real rig: calibrated kinematics, intrinsics and screen) or from a rig
//! file's `[world]` ([`PlanRig::from_world`]).

use super::error::WindowsError;
use super::lit_screen::LitScreen;
use super::occluders::{Occluders, OrientedBox};
use super::pose_for_view::PanTiltLimits;
use super::screen_points::ProjectedScreen;
use super::window::WindowScene;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vilcap_scene::calibration::PanTiltKinematics;
use vilcap_scene::world::{rotation_from_forward_up, Beam, BoardSpec, BoundingSphere, Intrinsics, World};
use vilcap_scene::RigFile;

/// A camera fixed in `W`: `world_from_camera` in the OpenCV frame (z forward, x right,
/// y down) and its pinhole (pixel centres at integer + 0.5; distortion is left out of
/// the view checks).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraPosition {
    pub name: String,
    pub world_from_camera: Isometry3<f64>,
    pub intrinsics: Intrinsics,
    pub width_px: u32,
    pub height_px: u32,
}

impl CameraPosition {
    pub fn position_m(&self) -> Point3<f64> {
        Point3::from(self.world_from_camera.translation.vector)
    }

    /// Pixel coordinates of a point in `W`; `None` behind the camera.
    pub fn project(&self, p_world: &Point3<f64>) -> Option<[f64; 2]> {
        let p = self.world_from_camera.inverse() * p_world;
        if !(p.z > 0.0) {
            return None;
        }
        let k = &self.intrinsics;
        Some([k.fx_px * p.x / p.z + k.cx_px, k.fy_px * p.y / p.z + k.cy_px])
    }

    /// Is `pixel` at least `margin_px` inside the image?
    pub fn within_image(&self, pixel: [f64; 2], margin_px: f64) -> bool {
        let [u, v] = pixel;
        u >= margin_px && v >= margin_px && u <= self.width_px as f64 - margin_px && v <= self.height_px as f64 - margin_px
    }
}

/// The fiducial board's tag grid in `B`: its outer corners and the tags' facing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardGeometry {
    pub corners_board_m: [Point3<f64>; 4],
    pub normal_board: Vector3<f64>,
}

impl BoardGeometry {
    pub fn from_spec(spec: &BoardSpec) -> BoardGeometry {
        let [hw, hh] = spec.grid_extent_m().map(|e| e / 2.0);
        let board_from_grid = spec.board_from_grid();
        let corners_board_m = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)].map(|(x, y)| board_from_grid * Point3::new(x, y, 0.0));
        BoardGeometry { corners_board_m, normal_board: board_from_grid.rotation * Vector3::z() }
    }

    pub fn centre_board_m(&self) -> Point3<f64> {
        Point3::from(self.corners_board_m.iter().map(|c| c.coords).sum::<Vector3<f64>>() / 4.0)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlanRig {
    pub kinematics: PanTiltKinematics,
    pub limits: PanTiltLimits,
    pub cameras: Vec<CameraPosition>,
    /// Lit screen, occluders and the object's reference point `o_B`.
    pub scene: WindowScene,
    pub board: BoardGeometry,
    /// The object's bounding sphere in `B` (for the beam check).
    pub object_bounds_board: BoundingSphere,
    /// The projector's beam (for the object-in-beam and lens-in-view checks); `None`
    /// when the projector's pose is not known, and then neither check is made.
    pub beam: Option<Beam>,
}

fn camera_pose(position_m: [f64; 3], forward: [f64; 3], up: [f64; 3]) -> Option<Isometry3<f64>> {
    let r = rotation_from_forward_up(forward, up)?;
    Some(Isometry3::from_parts(Translation3::from(Vector3::from(position_m)), UnitQuaternion::from_rotation_matrix(&r)))
}

impl PlanRig {
    /// From a rig file with a resolved `[world]`: the twin's true kinematics, the screen
    /// cut to the projector's beam, camera and projector bodies as occluders, the
    /// object's bounding-sphere centre as its reference point.
    pub fn from_world(rig: &RigFile, world: &World) -> Result<PlanRig, WindowsError> {
        let spec = &world.spec;
        let projected = projected_screen(rig, world)?;
        let (w, h) = (rig.projector.width_px, rig.projector.height_px);
        let planes = spec.screen.planes();
        let screen = LitScreen::in_beam(&planes, &projected.world_from_projector, &projected.intrinsics, w, h)?;
        let mut occluders = Occluders::default();
        let mut cameras = Vec::with_capacity(rig.cameras.len());
        for (i, cam) in rig.cameras.iter().enumerate() {
            let Some(optics) = spec.cameras.get(&cam.name) else {
                return Err(WindowsError::invalid(format!("world.cameras.{}", cam.name), "the camera has no optics in [world.cameras]"));
            };
            let Some(world_from_camera) = camera_pose(cam.position_m, cam.forward, optics.up) else {
                return Err(WindowsError::invalid(format!("cameras[{i}].forward"), "zero, or parallel to the camera's up"));
            };
            occluders.rig.push(OrientedBox::placed(world_from_camera, optics.body_box_min_m, optics.body_box_max_m));
            cameras.push(CameraPosition {
                name: cam.name.clone(),
                world_from_camera,
                intrinsics: optics.intrinsics(cam.width_px, cam.height_px),
                width_px: cam.width_px,
                height_px: cam.height_px,
            });
        }
        let p = &spec.projector;
        occluders.rig.push(OrientedBox::placed(projected.world_from_projector, p.body_box_min_m, p.body_box_max_m));
        let beam = Beam::new(projected.world_from_projector, &projected.intrinsics, w, h, &planes);
        Ok(PlanRig {
            kinematics: spec.pan_tilt.kinematics(),
            limits: PanTiltLimits::from_spec(&rig.pan_tilt),
            cameras,
            scene: WindowScene { screen, occluders, reference_point_board_m: Point3::from(world.object_bounds.centre_m) },
            board: BoardGeometry::from_spec(&spec.board),
            object_bounds_board: world.object_bounds,
            beam: Some(beam),
        })
    }
}

/// `s(p)` for a rig file's `[world]`: the projector's pinhole onto the screen planes.
pub fn projected_screen(rig: &RigFile, world: &World) -> Result<ProjectedScreen, WindowsError> {
    let p = &world.spec.projector;
    let (w, h) = (rig.projector.width_px, rig.projector.height_px);
    let world_from_projector =
        p.world_from_projector().ok_or_else(|| WindowsError::invalid("world.projector.forward", "the projector's orientation is missing or degenerate"))?;
    let intrinsics = p.intrinsics(w, h).ok_or_else(|| WindowsError::invalid("world.projector.fx_px", "the projector's intrinsics are missing"))?;
    let planes = world.spec.screen.planes();
    if planes.is_empty() {
        return Err(WindowsError::invalid("world.screen.normal", "zero, or parallel to the screen's up"));
    }
    Ok(ProjectedScreen { world_from_projector, intrinsics, width_px: w, height_px: h, screen: LitScreen::from_planes(&planes)? })
}
