//! Plans: for each view direction (board frame), every camera position that can take
//! it, with its pan/tilt angles, the directions it must light and its projector mask;
//! and for the others, why not.
//!
//! A camera position is refused for a view (in this order) when
//! - the projector's lens is in its image (it would look into the lamp);
//! - no pan/tilt inside the unit's limits gives the view (pose_for_view.rs);
//! - the object's bounding sphere may touch the projector's beam at that pose
//!   (`Beam::may_touch`: it would shadow the screen);
//! - the tags are not trackable: the board's normal is more than
//!   `max_tag_angle_rad` from the direction to the camera, or a corner of the tag grid
//!   is behind the camera or less than `image_margin_px` from its image's edge;
//! - its window is empty (it sees no lit screen), or every direction of it went to a
//!   better window (assign.rs): it has nothing to light.
//!
//! The windows of the remaining positions are made disjoint together (assign.rs), so a
//! view's shots sum to one lighting. A view no position can take has no shots.

use super::assign::{assign_directions, BrightSourceReport, BrightSources};
use super::coverage::LitShot;
use super::cube_map::{CubeMap, DirectionSet};
use super::error::{unit_or_err, WindowsError};
use super::mask::{projector_mask, ProjectorMask};
use super::plan_rig::{CameraPosition, PlanRig};
use super::pose_for_view::{pose_for_view, PoseError, ViewPose};
use super::screen_points::ScreenPoints;
use super::window::{rasterise_window, Window};
use nalgebra::{Point3, Vector3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// Largest angle between the board's normal and the direction to the camera at which
    /// tags still track.
    pub max_tag_angle_rad: f64,
    /// How far inside the image every corner of the tag grid must be.
    pub image_margin_px: f64,
}

/// Tags are read reliably to about 60° off their normal; corners 8 px inside the image.
impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions { max_tag_angle_rad: 60f64.to_radians(), image_margin_px: 8.0 }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("the projector's lens is in the camera's image at pixel ({:.0}, {:.0})", .pixel[0], .pixel[1])]
    ProjectorLensInView { pixel: [f64; 2] },
    #[error("no pose: {0}")]
    Pose(PoseError),
    #[error("the object (bounding sphere at {centre_world_m:?} m, radius {radius_m:.3} m) may touch the projector's beam")]
    ObjectInBeam { centre_world_m: [f64; 3], radius_m: f64 },
    #[error("the tags face {:.1}° away from the camera (at most {:.1}°)", .angle_rad.to_degrees(), .max_rad.to_degrees())]
    TagsTooOblique { angle_rad: f64, max_rad: f64 },
    #[error("corner {corner} of the tag grid is {}", match pixel { Some([u, v]) => format!("outside the camera's image or its margin (pixel ({u:.1}, {v:.1}))"), None => "behind the camera".to_string() })]
    BoardOutOfView { corner: usize, pixel: Option<[f64; 2]> },
    #[error("the camera position's window is empty: no lit screen seen from the object")]
    EmptyWindow,
    #[error("every direction of its window is lit better by another camera position")]
    NothingToLight,
}

/// One camera position's part of a view.
#[derive(Debug, Clone, PartialEq)]
pub struct Shot {
    /// Index into `PlanRig::cameras`.
    pub camera: usize,
    pub camera_name: String,
    pub pose: ViewPose,
    /// Its whole window at `o`, before assignment.
    pub window_sr: f64,
    /// The directions it must light (owned at texel centres; its mask also lights the
    /// unowned texels at their outline it owns most neighbours of, `Assignment::
    /// mask_directions_for`).
    pub directions: DirectionSet,
    pub directions_sr: f64,
    pub mask: ProjectorMask,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RefusedCamera {
    pub camera: usize,
    pub camera_name: String,
    pub reason: Refusal,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ViewPlan {
    /// Unit direction from the object toward the camera, in `B`.
    pub view_board: Vector3<f64>,
    pub shots: Vec<Shot>,
    pub refused: Vec<RefusedCamera>,
    /// Each bright source; its `window` is an index into `PlanRig::cameras`.
    pub bright_sources: Vec<BrightSourceReport>,
}

impl ViewPlan {
    pub fn can_be_had(&self) -> bool {
        !self.shots.is_empty()
    }

    /// The shots as coverage.rs takes them.
    pub fn lit_shots(&self) -> Vec<LitShot<'_>> {
        self.shots.iter().map(|s| LitShot { world_from_board: s.pose.world_from_board, directions: &s.directions }).collect()
    }
}

fn check_options(o: &PlanOptions) -> Result<(), WindowsError> {
    if !(o.max_tag_angle_rad > 0.0 && o.max_tag_angle_rad <= std::f64::consts::FRAC_PI_2) {
        return Err(WindowsError::invalid("max_tag_angle_rad", format!("{} is not in (0, π/2]", o.max_tag_angle_rad)));
    }
    if !(o.image_margin_px >= 0.0 && o.image_margin_px.is_finite()) {
        return Err(WindowsError::invalid("image_margin_px", format!("{} is not a finite margin ≥ 0", o.image_margin_px)));
    }
    Ok(())
}

/// The checks before a window is worth rasterising (module doc, items 1–4).
fn pose_checks(rig: &PlanRig, camera: &CameraPosition, view: &Vector3<f64>, options: &PlanOptions) -> Result<ViewPose, Refusal> {
    if let Some(beam) = &rig.beam {
        let lens = Point3::from(beam.world_from_projector.translation.vector);
        if let Some(pixel) = camera.project(&lens).filter(|p| camera.within_image(*p, 0.0)) {
            return Err(Refusal::ProjectorLensInView { pixel });
        }
    }
    let position = camera.position_m();
    let pose = pose_for_view(&rig.kinematics, &rig.limits, &position, &rig.scene.reference_point_board_m, view).map_err(Refusal::Pose)?;
    let t = &pose.world_from_board;
    if let Some(beam) = &rig.beam {
        let c = t * Point3::from(rig.object_bounds_board.centre_m);
        if beam.may_touch([c.x, c.y, c.z], rig.object_bounds_board.radius_m) {
            return Err(Refusal::ObjectInBeam { centre_world_m: [c.x, c.y, c.z], radius_m: rig.object_bounds_board.radius_m });
        }
    }
    let Some(to_camera) = (position - t * rig.board.centre_board_m()).try_normalize(1e-12) else {
        return Err(Refusal::BoardOutOfView { corner: 0, pixel: None });
    };
    let angle_rad = (t.rotation * rig.board.normal_board.normalize()).dot(&to_camera).clamp(-1.0, 1.0).acos();
    if angle_rad > options.max_tag_angle_rad {
        return Err(Refusal::TagsTooOblique { angle_rad, max_rad: options.max_tag_angle_rad });
    }
    for (corner, c) in rig.board.corners_board_m.iter().enumerate() {
        let pixel = camera.project(&(t * c));
        if !pixel.is_some_and(|p| camera.within_image(p, options.image_margin_px)) {
            return Err(Refusal::BoardOutOfView { corner, pixel });
        }
    }
    Ok(pose)
}

/// Plan every view in `views_board` (module doc). `screen` gives `s(p)` for the masks;
/// `bright` (on `map`) keeps each bright source in one window.
pub fn plan_views(
    rig: &PlanRig,
    map: &CubeMap,
    views_board: &[Vector3<f64>],
    screen: &dyn ScreenPoints,
    bright: Option<&BrightSources>,
    options: &PlanOptions,
) -> Result<Vec<ViewPlan>, WindowsError> {
    check_options(options)?;
    let views = views_board.iter().enumerate().map(|(i, v)| unit_or_err(v, &format!("views_board[{i}]"))).collect::<Result<Vec<_>, _>>()?;
    views.iter().map(|view| plan_view(rig, map, view, screen, bright, options)).collect()
}

fn plan_view(
    rig: &PlanRig,
    map: &CubeMap,
    view: &Vector3<f64>,
    screen: &dyn ScreenPoints,
    bright: Option<&BrightSources>,
    options: &PlanOptions,
) -> Result<ViewPlan, WindowsError> {
    let mut refused = Vec::new();
    let refuse = |camera: usize, reason: Refusal| RefusedCamera { camera, camera_name: rig.cameras[camera].name.clone(), reason };
    // Camera positions past the pose checks, with their poses and windows.
    let (mut camera_of, mut poses, mut windows): (Vec<usize>, Vec<ViewPose>, Vec<Window>) = (Vec::new(), Vec::new(), Vec::new());
    for (i, camera) in rig.cameras.iter().enumerate() {
        match pose_checks(rig, camera, view, options) {
            Err(Refusal::Pose(PoseError::Input(e))) => return Err(e),
            Err(reason) => refused.push(refuse(i, reason)),
            Ok(pose) => {
                let window = rasterise_window(map, &rig.scene, &pose.world_from_board);
                if window.lit.is_empty() {
                    refused.push(refuse(i, Refusal::EmptyWindow));
                } else {
                    camera_of.push(i);
                    poses.push(pose);
                    windows.push(window);
                }
            }
        }
    }
    let assignment = assign_directions(map, &windows, bright)?;
    let mut shots = Vec::new();
    for (k, (&camera, pose)) in camera_of.iter().zip(poses).enumerate() {
        let directions = assignment.directions_for(k);
        if directions.is_empty() {
            refused.push(refuse(camera, Refusal::NothingToLight));
            continue;
        }
        let mask = projector_mask(map, &assignment.mask_directions_for(map, k), screen, &pose.world_from_board, &rig.scene.reference_point_board_m);
        shots.push(Shot {
            camera,
            camera_name: rig.cameras[camera].name.clone(),
            pose,
            window_sr: windows[k].solid_angle_sr(map),
            directions_sr: directions.solid_angle_sr(map),
            directions,
            mask,
        });
    }
    refused.sort_by_key(|r| r.camera);
    let mut bright_sources = assignment.bright_sources;
    for b in &mut bright_sources {
        b.window = b.window.map(|k| camera_of[k]);
    }
    Ok(ViewPlan { view_board: *view, shots, refused, bright_sources })
}
