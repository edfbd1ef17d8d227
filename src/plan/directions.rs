//! `directions` segments: view directions in the board frame (where the camera should
//! see the object from), planned into pan/tilt poses by the window planner
//! (`vilcap_illumination::windows::plan_views`) on the rig's geometry. For each
//! direction and camera position: a pose inside the unit's limits (and its backlash
//! approach point), the projector's lens out of view, the object out of the beam, the
//! tags trackable, a window with something to light; or why not. A direction some
//! camera position can take becomes one pose per such position; one none can take is
//! reported with the reasons and left out. A segment none of whose directions can be
//! had is an error.
//!
//! The rig's geometry is its `[world]` (the twin's): a rig file without one is refused
//! here, since planning a real rig from its calibration (its screen points, kinematics,
//! camera poses and bodies) is not written yet.

use std::cell::RefCell;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use vilcap_illumination::windows::{plan_views, projected_screen, CubeMap, PlanOptions, PlanRig};
use vilcap_scene::world::World;
use vilcap_scene::{InputError, InputErrorKind, LoadedRig, RigFile};

use super::fault::Faults;
use super::poses::check_view;
use super::types::{Plan, View};

/// Cube-map texels per face edge for the windows (about 2.8°): enough to tell an empty
/// window and to share directions between camera positions.
const FACE_TEXELS: usize = 32;

/// One camera position's pose for a direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectionShot {
    pub camera: String,
    pub pan_deg: f64,
    pub tilt_deg: f64,
    /// The camera's direction at that pose against the one asked for.
    pub residual_deg: f64,
    /// The screen's window at the object's reference point, and the part of it this
    /// position lights (the rest goes to a better position).
    pub window_sr: f64,
    pub lit_sr: f64,
}

/// What became of one asked direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectionOutcome {
    /// Index of the segment and of the direction in its `directions_deg`.
    pub segment: usize,
    pub direction: usize,
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
    pub shots: Vec<DirectionShot>,
    /// Per camera position that cannot take it: (camera, why).
    pub refused: Vec<(String, String)>,
}

/// The unit vector from the object toward the camera: azimuth from +x_B toward +y_B,
/// elevation above the board's plane.
pub fn direction_board(azimuth_deg: f64, elevation_deg: f64) -> Vector3<f64> {
    let (a, e) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
}

/// Each directions pose's projector mask (row-major, 1 = lit) with its view: the
/// planner run again on the rig's world for the plan's directions (it is deterministic,
/// so the views are the planned ones bit for bit). Empty for a plan without directions.
pub fn direction_masks(plan: &Plan, rig: &RigFile, world: &World) -> Result<Vec<(View, Vec<u8>)>, String> {
    let asked: Vec<Vector3<f64>> = plan.directions.iter().filter(|d| !d.shots.is_empty()).map(|d| direction_board(d.azimuth_deg, d.elevation_deg)).collect();
    if asked.is_empty() {
        return Ok(Vec::new());
    }
    let plan_rig = PlanRig::from_world(rig, world).map_err(|e| e.to_string())?;
    let screen = projected_screen(rig, world).map_err(|e| e.to_string())?;
    let map = CubeMap::new(FACE_TEXELS).map_err(|e| e.to_string())?;
    let plans = plan_views(&plan_rig, &map, &asked, &screen, None, &PlanOptions::default()).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for (planned, outcome) in plans.iter().zip(plan.directions.iter().filter(|d| !d.shots.is_empty())) {
        for shot in planned.shots.iter().filter(|s| outcome.shots.iter().any(|o| o.camera == s.camera_name)) {
            let (w, h) = (shot.mask.width_px(), shot.mask.height_px());
            let mask = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| u8::from(shot.mask.is_lit(x, y))).collect();
            out.push((View { pan_rad: shot.pose.pan_rad, tilt_rad: shot.pose.tilt_rad }, mask));
        }
    }
    Ok(out)
}

/// The poses of a `directions` segment, in the order asked (a direction's camera
/// positions in the rig's order), and what became of each direction.
pub fn plan_directions(directions_deg: &[[f64; 2]], segment: usize, rig: &LoadedRig, faults: Faults) -> Result<(Vec<View>, Vec<DirectionOutcome>), InputError> {
    let fault = |kind, key: &str, reason: String| faults.entry(kind, "segments", segment, key, reason);
    if directions_deg.is_empty() {
        return Err(fault(InputErrorKind::EmptyPlan, "directions_deg", "no directions: the segment has no poses".into()));
    }
    for (i, [az, el]) in directions_deg.iter().enumerate() {
        if !(az.is_finite() && el.is_finite() && (-90.0..=90.0).contains(el)) {
            return Err(fault(InputErrorKind::InvalidValue, "directions_deg", format!("direction {i}: [{az}, {el}]: an azimuth and an elevation in [-90°, 90°], finite")));
        }
    }
    let Some(world) = rig.world.as_ref() else {
        let reason = format!(
            "rig `{}` has no [world]: planning directions needs the rig's geometry, and planning from a real rig's calibration is not written yet; give pan/tilt angles in a `views` segment",
            rig.rig.name
        );
        return Err(fault(InputErrorKind::Contradiction, "kind", reason));
    };
    let planner_failed = |e: String| fault(InputErrorKind::Contradiction, "kind", format!("the planner cannot use rig `{}`: {e}", rig.rig.name));
    let plan_rig = PlanRig::from_world(&rig.rig, world).map_err(|e| planner_failed(e.to_string()))?;
    let screen = projected_screen(&rig.rig, world).map_err(|e| planner_failed(e.to_string()))?;
    let map = CubeMap::new(FACE_TEXELS).map_err(|e| planner_failed(e.to_string()))?;
    let asked: Vec<Vector3<f64>> = directions_deg.iter().map(|[az, el]| direction_board(*az, *el)).collect();
    let plans = plan_views(&plan_rig, &map, &asked, &screen, None, &PlanOptions::default()).map_err(|e| planner_failed(e.to_string()))?;
    let (mut views, mut outcomes) = (Vec::new(), Vec::with_capacity(plans.len()));
    for (i, (plan, [az, el])) in plans.iter().zip(directions_deg).enumerate() {
        let mut outcome = DirectionOutcome { segment, direction: i, azimuth_deg: *az, elevation_deg: *el, shots: Vec::new(), refused: Vec::new() };
        for r in &plan.refused {
            outcome.refused.push((r.camera_name.clone(), r.reason.to_string()));
        }
        for shot in &plan.shots {
            let (pan_deg, tilt_deg) = (shot.pose.pan_rad.to_degrees(), shot.pose.tilt_rad.to_degrees());
            // The planner keeps the pose inside the limits; the backlash approach
            // point below it must be too.
            let why = RefCell::new(None);
            let inside = check_view(pan_deg, tilt_deg, rig, |kind, _, reason| {
                *why.borrow_mut() = Some(reason.clone());
                fault(kind, "directions_deg", reason)
            });
            if inside.is_err() {
                outcome.refused.push((shot.camera_name.clone(), why.into_inner().unwrap_or_default()));
                continue;
            }
            views.push(View { pan_rad: shot.pose.pan_rad, tilt_rad: shot.pose.tilt_rad });
            outcome.shots.push(DirectionShot {
                camera: shot.camera_name.clone(),
                pan_deg,
                tilt_deg,
                residual_deg: shot.pose.residual_rad.to_degrees(),
                window_sr: shot.window_sr,
                lit_sr: shot.directions_sr,
            });
        }
        outcomes.push(outcome);
    }
    if views.is_empty() {
        let reasons: Vec<String> = outcomes.iter().map(|o| format!("[{}, {}]: {}", o.azimuth_deg, o.elevation_deg, o.refused.iter().map(|(c, r)| format!("{c}: {r}")).collect::<Vec<_>>().join("; "))).collect();
        return Err(fault(InputErrorKind::EmptyPlan, "directions_deg", format!("no direction can be had: {}", reasons.join(" | "))));
    }
    Ok((views, outcomes))
}
