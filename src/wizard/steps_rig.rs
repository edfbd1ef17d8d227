//! The rig's geometric steps on the twin: the planar screen, the mirrored sphere, the
//! pan/tilt unit's kinematics and the object's registration to the board.
//!
//! Each runs the bench's measurement and fit (`bench::calibration_screen`,
//! `calibration_sphere`, `calibration_kinematics`, `calibration_registration`) on the
//! context's rig with the step's seed, and judges it only by what a person at the rig
//! can see: the fit's own residuals, how much of the pattern was seen, what was
//! dropped. The twin's truth judges the benches, never a step.
//!
//! - **planar-screen**: the calibration camera beside the projector sees the tracking
//!   board (at pan = tilt = 0, where the rig file's `[world]` puts it), a printed sheet
//!   per screen plane and the projector's own tags; each plane's homography is judged by
//!   its points' residuals on the plane and their count.
//! - **sphere**: a chrome sphere at the object's place, seen by a long-lens camera at the
//!   step's camera's place: its outline gives its centre, the blocks it reflects give the
//!   dense map, met with the screen plane of the accepted planar-screen step (the rig
//!   file's `[world.screen]` when there is none). Judged by the map's residual, the
//!   outline fit's, the blocks used and the disc share the rim rule keeps; with a planar
//!   screen, its points at the blocks beside the sphere's (reported).
//! - **kinematics**: the board tracked over a pan × tilt grid within the unit's limits;
//!   judged by the fit's residual over the poses and the poses tracked. The fit, in the
//!   pose camera's frame, goes into the rig frame through the camera's extrinsics.
//! - **registration**: a scan of the object on the board registered to the capture's
//!   copy by ICP (from the nominal placement, or from marked points); judged by its RMS
//!   and the scan points it kept on the mesh.

use super::step::{StepContext, StepId, StepOutcome};
use crate::bench::calibration_kinematics::{measure_kinematics, twin_unit, TRACKED_SIGMA};
use crate::bench::calibration_registration::measure_registration;
use crate::bench::calibration_screen::{measure_planar_screen, screen_setup};
use crate::bench::calibration_sphere::{measure_limb, measure_sphere, sphere_rig, SPHERE_RADIUS_M};
use crate::bench::figure::{Bound, Figure, Kind};
use crate::wizard::Preview;
use nalgebra::{Point2, Point3};
use std::collections::BTreeMap;
use vilcap_apriltag::frame_to_gray;
use vilcap_calibrate::{BlockOutcome, ScanConfig, MIN_KINEMATICS_POSES, MIN_SCREEN_POINTS_PER_PLANE, OUTLIER_FACTOR};
use vilcap_scene::calibration::{CalibrationSet, ScreenGeometry};
use vilcap_twin::hash::{splitmix64, unit_from_hash};
use vilcap_twin::rig::PreparedRig;

/// A plane's points' RMS residual on the plane (the twin: ≈ 0.1 mm).
pub const SCREEN_PLANE_RMS_MAX_MM: f64 = 0.5;
/// A plane's worst point (the twin: ≈ 0.5 mm).
pub const SCREEN_PLANE_RESIDUAL_MAX_MM: f64 = 2.0;
/// The sphere's dense map against its blocks' screen points (the twin: ≈ 0.12 mm).
pub const SPHERE_MAP_RMS_MAX_MM: f64 = 1.0;
/// The outline fit's RMS (the twin: ≈ 0.03 px).
pub const SPHERE_LIMB_RMS_MAX_PX: f64 = 0.3;
/// The sphere's screen points against the planar homography's at the same projector
/// pixels (the twin: ≈ 0.9 mm, mostly the outline fit's bias along the line of sight; a
/// radius 2 % off gives ≈ 9 mm).
pub const SPHERE_VS_PLANAR_RMS_MAX_MM: f64 = 5.0;
/// Shares of the grid's blocks used and of the disc the rim rule keeps.
pub const SPHERE_BLOCKS_USED_MIN: f64 = 0.8;
pub const SPHERE_UNMASKED_MIN: f64 = 0.8;
/// The kinematics fit over its poses (the twin: ≈ 0.026° and 0.02 mm).
pub const KINEMATICS_ROTATION_RMS_MAX_DEG: f64 = 0.1;
pub const KINEMATICS_CENTRE_RMS_MAX_MM: f64 = 0.2;
/// Share of the grid's poses the board must be tracked in.
pub const KINEMATICS_TRACKED_MIN: f64 = 0.9;
pub const KINEMATICS_DEFAULT_POSES: usize = 45;
/// The scan's RMS distance from the mesh (the twin: ≈ 0.2 mm; the copy's own noise
/// is 0.3 mm).
pub const REGISTRATION_RMS_MAX_MM: f64 = 0.6;
/// Marked points' RMS after their fit.
pub const REGISTRATION_MARKED_RMS_MAX_MM: f64 = 1.5;
/// Scan points kept on the mesh, per vertex of the mesh (the twin: ≈ 2).
pub const REGISTRATION_INLIERS_PER_VERTEX_MIN: f64 = 0.5;

fn check(name: &str, value: f64, unit: &str, bound: Bound) -> Figure {
    Figure::new(name, value, unit, bound, Kind::Accuracy)
}

fn world_of<'a>(ctx: &'a StepContext, step: StepId) -> Result<&'a vilcap_scene::world::World, String> {
    ctx.rig.world.as_ref().ok_or_else(|| format!("{}: rig {} has no [world]: the twin has nothing to render (a real rig's step needs its devices)", step.name(), ctx.rig.rig.name))
}

fn rig_projector_px(ctx: &StepContext) -> [u32; 2] {
    [ctx.rig.rig.projector.width_px, ctx.rig.rig.projector.height_px]
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

pub fn planar_screen(ctx: &StepContext) -> Result<StepOutcome, String> {
    let step = StepId::PlanarScreen;
    let err = |e: String| format!("{}: {e}", step.name());
    let (world, world_from_board, tracking, _) = screen_setup(ctx.rig).map_err(err)?;
    let rig = PreparedRig::new(world).map_err(|e| err(e.to_string()))?;
    let pin = &rig.world().projector.pinhole;
    let [pw, ph] = rig_projector_px(ctx);
    if [pin.width_px, pin.height_px] != [pw, ph] {
        return Err(err(format!("the twin's projector is {} × {} px, the rig's {pw} × {ph}", pin.width_px, pin.height_px)));
    }
    let m = measure_planar_screen(&rig, &world_from_board, &tracking, ctx.step_seed(step), ctx.threads).map_err(err)?;
    let fit = &m.fit;
    let mut checks = Vec::new();
    let mut residuals = BTreeMap::new();
    let mut notes = Vec::new();
    for (k, p) in fit.planes.iter().enumerate() {
        checks.push(check(&format!("screen_plane{k}_points"), p.points_used as f64, "points", Bound::AtLeast(MIN_SCREEN_POINTS_PER_PLANE as f64)));
        checks.push(check(&format!("screen_plane{k}_fit_rms_mm"), p.rms_m * 1e3, "mm", Bound::AtMost(SCREEN_PLANE_RMS_MAX_MM)));
        checks.push(check(&format!("screen_plane{k}_fit_max_mm"), p.max_m * 1e3, "mm", Bound::AtMost(SCREEN_PLANE_RESIDUAL_MAX_MM)));
        checks.push(check(&format!("screen_plane{k}_outliers_dropped"), p.outliers_dropped as f64, "points", Bound::Reported));
        residuals.insert(format!("screen_plane{k}_fit_rms_m"), p.rms_m);
        residuals.insert(format!("screen_plane{k}_fit_max_m"), p.max_m);
        if p.outliers_dropped > 0 {
            notes.push(format!("plane {k}: {} left out as outliers (more than {OUTLIER_FACTOR} × the median residual)", plural(p.outliers_dropped, "point", "points")));
        }
    }
    checks.push(check("screen_tags_found", m.tags_found as f64, "tags", Bound::Reported));
    checks.push(check("screen_tags_dropped", fit.groups_dropped as f64, "tags", Bound::Reported));
    if fit.groups_dropped > 0 {
        notes.push(format!("{} left out: a corner missed every plane or the tag spans the fold", plural(fit.groups_dropped, "projected tag", "projected tags")));
    }
    if fit.geometry.fold.is_some() {
        checks.push(check("screen_fold_misassigned", fit.fold_misassigned as f64, "points", Bound::Reported));
        if fit.fold_misassigned > 0 {
            notes.push(format!("{} on the other side of the fitted fold than the plane their ray met", plural(fit.fold_misassigned, "point lies", "points lie")));
        }
    }
    let inputs = vec![format!(
        "planar-screen: 1 image, {}, {} projected tags found ({} points); the tracking board at pan = tilt = 0 as the rig file's [world] places it",
        plural(m.sheets, "sheet", "sheets"),
        m.tags_found,
        m.points
    )];
    let preview = Some(Preview::from_gray(&m.image, format!("the projected tags on the screen: {} of {} found", m.tags_found, m.pattern.tag_ids().count())));
    let geometry = m.fit.geometry.clone();
    Ok(StepOutcome { checks, residuals, inputs, notes, preview, apply: Box::new(move |set| set.screen = Some(geometry.clone())) })
}

/// The screen with the tags projected, as the planar-screen step's camera sees it; for
/// the live preview (the person checks the screen is lit and the sheets are up).
pub(super) fn look_planar_screen(ctx: &StepContext, k: usize) -> Result<Preview, String> {
    let (world, _, _, _) = screen_setup(ctx.rig)?;
    let rig = PreparedRig::new(world).map_err(|e| e.to_string())?;
    let gray = crate::bench::calibration_screen::planar_screen_look(&rig, splitmix64(ctx.step_seed(StepId::PlanarScreen) ^ 0x100C ^ k as u64), ctx.threads)?;
    Ok(Preview::from_gray(&gray, "the screen with the tags projected now".into()))
}

/// The tracking board on the unit, turning a step per look; for the live preview.
pub(super) fn look_kinematics(ctx: &StepContext, k: usize) -> Result<Preview, String> {
    let unit = twin_unit(ctx.rig)?;
    let frame = crate::bench::calibration_kinematics::kinematics_look(&unit, k, splitmix64(ctx.step_seed(StepId::Kinematics) ^ 0x100C), ctx.threads)?;
    Ok(Preview::from_gray(&frame_to_gray(&frame).map_err(|e| e.to_string())?, format!("the tracking board on the unit now (look {k})")))
}

/// The mirrored sphere at the object's place before the step's camera, as the sphere
/// step sets it up; for the live preview.
pub(super) fn look_sphere(ctx: &StepContext, k: usize) -> Result<Preview, String> {
    let world = world_of(ctx, StepId::Sphere)?;
    let rig_world = crate::twin_world::rig_world(&ctx.rig.rig, world, 1).map_err(|e| e.to_string())?;
    let o_board = Point3::from(rig_world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m));
    let o = world.world_from_board(0.0, 0.0) * o_board;
    let camera = ctx.rig.rig.cameras.iter().find(|c| c.name == ctx.camera).ok_or_else(|| format!("the rig has no camera `{}`", ctx.camera))?;
    let s = sphere_rig(rig_world, o, SPHERE_RADIUS_M, camera.position_m)?;
    let (limb, _) = measure_limb(&s, SPHERE_RADIUS_M, splitmix64(ctx.step_seed(StepId::Sphere) ^ k as u64), ctx.threads)?;
    Ok(Preview::scaled_to_peak(limb.width_px, limb.height_px, &limb.pixels, format!("the mirrored sphere now ({} × {} px around its disc)", limb.width_px, limb.height_px)))
}

pub fn sphere(ctx: &StepContext) -> Result<StepOutcome, String> {
    let step = StepId::Sphere;
    let err = |e: String| format!("{}: {e}", step.name());
    let world = world_of(ctx, step)?;
    let rig_world = crate::twin_world::rig_world(&ctx.rig.rig, world, 1).map_err(|e| err(e.to_string()))?;
    let o_board = Point3::from(rig_world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m));
    let o = world.world_from_board(0.0, 0.0) * o_board;
    let camera = ctx.rig.rig.cameras.iter().find(|c| c.name == ctx.camera).ok_or_else(|| err(format!("the rig has no camera `{}`", ctx.camera)))?;
    let mut notes = Vec::new();
    // The screen plane the reflected rays meet: the accepted planar step's, else the rig file's.
    let (world_from_plane, plane_source) = match &ctx.so_far.screen {
        Some(s) if s.planes.len() == 1 => (s.planes[0].world_from_plane.to_isometry(), "the planar-screen step's plane"),
        Some(s) => return Err(err(format!("the screen has {} planes: the sphere's map is for a flat screen", s.planes.len()))),
        None => match rig_world.screen.panels.as_slice() {
            [panel] => {
                notes.push("no planar-screen calibration yet: the reflected rays meet the screen plane as the rig file's [world.screen] places it".into());
                (panel.world_from_panel, "the rig file's [world.screen] plane")
            }
            panels => return Err(err(format!("the screen has {} planes: the sphere's map is for a flat screen", panels.len()))),
        },
    };
    let planar = ctx.so_far.screen.clone();
    let s = sphere_rig(rig_world, o, SPHERE_RADIUS_M, camera.position_m).map_err(err)?;
    if s.projector_px() != rig_projector_px(ctx) {
        return Err(err(format!("the twin's projector is {:?} px, the rig's {:?}", s.projector_px(), rig_projector_px(ctx))));
    }
    let m = measure_sphere(&s, &world_from_plane, SPHERE_RADIUS_M, ctx.step_seed(step), ctx.threads).map_err(err)?;
    let (fit, lf) = (&m.fit, &m.limb_fit);
    let limb_rms_px = lf.residual_rms_rad * s.camera_focal_px();
    let shown = m.blocks_shown.max(1) as f64;
    let mut checks = vec![
        check("sphere_blocks_used_share", fit.blocks_used as f64 / shown, "ratio", Bound::AtLeast(SPHERE_BLOCKS_USED_MIN)),
        check("sphere_unmasked_share", lf.unmasked_share, "ratio", Bound::AtLeast(SPHERE_UNMASKED_MIN)),
        check("sphere_map_residual_rms_mm", fit.residual_rms_m * 1e3, "mm", Bound::AtMost(SPHERE_MAP_RMS_MAX_MM)),
        check("sphere_limb_rms_px", limb_rms_px, "px", Bound::AtMost(SPHERE_LIMB_RMS_MAX_PX)),
        check("sphere_blobs_found", m.blobs_all_lit as f64, "blobs", Bound::Reported),
        check("sphere_blocks_decoded", m.blocks_decoded as f64, "blocks", Bound::Reported),
        check("sphere_blocks_masked", fit.blocks_masked as f64, "blocks", Bound::Reported),
        check("sphere_blocks_dropped", fit.blocks_dropped as f64, "blocks", Bound::Reported),
    ];
    let mut residuals = BTreeMap::from([("sphere_map_residual_rms_m".to_string(), fit.residual_rms_m), ("sphere_limb_rms_rad".to_string(), lf.residual_rms_rad)]);
    // Two measurements of the same screen points: the planar homography's, the sphere's
    // (an earlier sphere's dense map in the set is not the planar step's).
    if let Some(planar) = planar.map(|p| ScreenGeometry { dense_map: None, ..p }) {
        let d: Vec<f64> = fit.blocks.iter().filter(|b| b.outcome == BlockOutcome::Used).filter_map(|b| planar.screen_point_m(Point2::from(b.projector_px)).map(|p| (p - Point3::from(b.screen_point_m)).norm())).collect();
        if !d.is_empty() {
            let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
            checks.push(check("sphere_vs_planar_rms_mm", rms * 1e3, "mm", Bound::AtMost(SPHERE_VS_PLANAR_RMS_MAX_MM)));
            checks.push(check("sphere_vs_planar_max_mm", d.iter().copied().fold(0.0, f64::max) * 1e3, "mm", Bound::Reported));
            residuals.insert("sphere_vs_planar_rms_m".into(), rms);
        }
    }
    let undecoded = m.blocks_shown.saturating_sub(m.blocks_decoded);
    if undecoded > 0 {
        notes.push(format!("{} of {} not found or not decoded", plural(undecoded, "block", "blocks"), m.blocks_shown));
    }
    for (what, outcome, n) in [
        ("beyond the rim rule (75° incidence)", BlockOutcome::Masked, fit.blocks_masked),
        ("missed the sphere or the plane", BlockOutcome::Missed, fit.blocks_missed),
        ("off the map: dropped as outliers", BlockOutcome::Outlier, fit.blocks_dropped),
    ] {
        if n > 0 {
            let at: Vec<String> = fit.blocks.iter().filter(|b| b.outcome == outcome).map(|b| format!("({:.0}, {:.0})", b.projector_px[0], b.projector_px[1])).collect();
            notes.push(format!("{} {what}: projector px {}", plural(n, "block", "blocks"), at.join(", ")));
        }
    }
    let inputs = vec![format!("sphere: 1 limb image, {} block frames ({} blocks shown, {} decoded), radius {} mm; screen plane: {plane_source}", m.frames, m.blocks_shown, m.blocks_decoded, SPHERE_RADIUS_M * 1e3)];
    let preview = Some(Preview::scaled_to_peak(m.limb.width_px, m.limb.height_px, &m.limb.pixels, format!("the mirrored sphere's outline ({} × {} px around its disc)", m.limb.width_px, m.limb.height_px)));
    let geometry = m.fit.geometry.clone();
    let apply = Box::new(move |set: &mut CalibrationSet| match &mut set.screen {
        Some(screen) => screen.dense_map = geometry.dense_map.clone(),
        None => set.screen = Some(geometry.clone()),
    });
    Ok(StepOutcome { checks, residuals, inputs, notes, preview, apply })
}

/// A pan × tilt grid of at most `poses` (the bench's 9 × 5 at 45), both axes at least 2
/// settings, pan the longer.
pub fn kinematics_grid(poses: usize) -> [usize; 2] {
    let tilt = ((poses as f64 * 5.0 / 9.0).sqrt().round() as usize).max(2);
    [(poses / tilt).max(2), tilt]
}

pub fn kinematics(ctx: &StepContext) -> Result<StepOutcome, String> {
    let step = StepId::Kinematics;
    let err = |e: String| format!("{}: {e}", step.name());
    let poses = ctx.param(step, "poses").map_err(err)?;
    let [pan_steps, tilt_steps] = kinematics_grid(poses);
    let unit = twin_unit(ctx.rig).map_err(err)?;
    let m = measure_kinematics(&unit, pan_steps, tilt_steps, ctx.step_seed(step), ctx.threads).map_err(err)?;
    let fit = &m.fit;
    let shown = pan_steps * tilt_steps;
    let tracked_min = ((KINEMATICS_TRACKED_MIN * shown as f64).ceil() as usize).max(MIN_KINEMATICS_POSES);
    let rig_kinematics = m.rig_kinematics();
    let checks = vec![
        check("kinematics_poses_tracked", m.observations.len() as f64, "poses", Bound::AtLeast(tracked_min as f64)),
        check("kinematics_fit_rotation_rms_deg", fit.rotation_rms_deg(), "deg", Bound::AtMost(KINEMATICS_ROTATION_RMS_MAX_DEG)),
        check("kinematics_fit_centre_rms_mm", fit.translation_rms_mm(), "mm", Bound::AtMost(KINEMATICS_CENTRE_RMS_MAX_MM)),
        check("kinematics_non_orthogonality_deg", rig_kinematics.non_orthogonality_rad().to_degrees(), "deg", Bound::Reported),
        check("kinematics_pan_axis_direction_sigma_deg", fit.pan_axis_direction_sigma_rad.to_degrees(), "deg", Bound::Reported),
        check("kinematics_tilt_axis_direction_sigma_deg", fit.tilt_axis_direction_sigma_rad.to_degrees(), "deg", Bound::Reported),
    ];
    let residuals = BTreeMap::from([
        ("kinematics_rotation_rms_rad".to_string(), fit.rotation_rms_rad),
        ("kinematics_translation_rms_m".to_string(), fit.translation_rms_m),
        ("kinematics_pan_axis_direction_sigma_rad".to_string(), fit.pan_axis_direction_sigma_rad),
        ("kinematics_tilt_axis_direction_sigma_rad".to_string(), fit.tilt_axis_direction_sigma_rad),
        ("kinematics_pan_axis_point_sigma_m".to_string(), fit.pan_axis_point_sigma_m),
        ("kinematics_tilt_axis_point_sigma_m".to_string(), fit.tilt_axis_point_sigma_m),
    ]);
    let mut notes = Vec::new();
    if !m.missed_readings_rad.is_empty() {
        let at: Vec<String> = m.missed_readings_rad.iter().map(|r| format!("({:.1}°, {:.1}°)", r[0].to_degrees(), r[1].to_degrees())).collect();
        notes.push(format!("no board tracked at {} (pan, tilt): left out", plural(at.len(), "pose", "poses")) + &format!(" {}", at.join(", ")));
    }
    // A pose far off the others: four times the RMS and five times the tracker's σ.
    for (o, r) in m.observations.iter().zip(&fit.residuals) {
        if r.rotation_rad > (4.0 * fit.rotation_rms_rad).max(5.0 * TRACKED_SIGMA.rotation_rad) || r.translation_m > (4.0 * fit.translation_rms_m).max(5.0 * TRACKED_SIGMA.translation_m) {
            notes.push(format!("the pose at ({:.1}°, {:.1}°) is off the fit by {:.3}° and {:.3} mm", o.pan_rad.to_degrees(), o.tilt_rad.to_degrees(), r.rotation_rad.to_degrees(), r.translation_m * 1e3));
        }
    }
    let inputs = vec![format!("kinematics: {shown} poses ({pan_steps} pan × {tilt_steps} tilt over the unit's limits), the board tracked in {}", m.observations.len())];
    let preview = match &m.middle_frame {
        Some(frame) => Some(Preview::from_gray(&frame_to_gray(frame).map_err(|e| err(e.to_string()))?, "the tracking board at the grid's middle pose".into())),
        None => None,
    };
    Ok(StepOutcome { checks, residuals, inputs, notes, preview, apply: Box::new(move |set| set.pan_tilt = Some(rig_kinematics.clone())) })
}

pub fn registration(ctx: &StepContext) -> Result<StepOutcome, String> {
    let step = StepId::Registration;
    let err = |e: String| format!("{}: {e}", step.name());
    let board_points = ctx.param(step, "board_points").map_err(err)?;
    let marked_points = ctx.param(step, "marked_points").map_err(err)?;
    let world = world_of(ctx, step)?;
    let seed = ctx.step_seed(step);
    let draw = move |i: usize| 2.0 * unit_from_hash(splitmix64(seed ^ splitmix64(i as u64))) - 1.0;
    let m = measure_registration(world, &draw, board_points, marked_points, &ScanConfig::default()).map_err(err)?;
    let fit = &m.fit;
    let max_m = fit.residuals_m.iter().copied().fold(0.0, f64::max);
    let mut checks = vec![
        check("registration_rms_mm", fit.registration.rms_error_m * 1e3, "mm", Bound::AtMost(REGISTRATION_RMS_MAX_MM)),
        check("registration_inliers", fit.inliers as f64, "points", Bound::AtLeast((REGISTRATION_INLIERS_PER_VERTEX_MIN * m.mesh_vertices as f64).ceil())),
        check("registration_max_mm", max_m * 1e3, "mm", Bound::Reported),
        check("registration_icp_rounds", fit.rounds as f64, "rounds", Bound::Reported),
        check("registration_moved_from_start_mm", (m.start.inverse() * fit.registration.board_from_mesh()).translation.vector.norm() * 1e3, "mm", Bound::Reported),
    ];
    let mut residuals = BTreeMap::from([("registration_rms_m".to_string(), fit.registration.rms_error_m), ("registration_max_m".to_string(), max_m)]);
    let mut inputs = vec![format!("registration: 1 scan of the object on the board, {} points; mesh: the capture's copy ({} vertices, {})", m.scan_points, m.mesh_vertices, m.mesh_sha256)];
    if let Some(marked) = &m.marked {
        checks.push(check("registration_marked_rms_mm", marked.registration.rms_error_m * 1e3, "mm", Bound::AtMost(REGISTRATION_MARKED_RMS_MAX_MM)));
        residuals.insert("registration_marked_rms_m".into(), marked.registration.rms_error_m);
        inputs.push(format!("registration: {} points marked on the mesh and the board (ICP's start)", marked.residuals_m.len()));
    }
    let mut notes = Vec::new();
    let outside = m.scan_points - fit.inliers;
    if outside > 0 {
        notes.push(format!("{} of {} farther than the 3 mm gate from the mesh (the board, strays): not used", plural(outside, "scan point", "scan points"), m.scan_points));
    }
    let registration = m.fit.registration.clone();
    Ok(StepOutcome { checks, residuals, inputs, notes, preview: None, apply: Box::new(move |set| set.mesh_registration = Some(registration.clone())) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
    use vilcap_scene::calibration::{CalibrationSet, CalibrationSource, Provenance};
    use vilcap_scene::LoadedRig;

    /// ICP at the library's own 0.1 µm converges on every seeded scan of the twin's
    /// object (nearest-vertex matching that loops over a few poses counts as settled).
    #[test]
    fn icp_converges_on_every_seeded_scan() {
        let rig = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap();
        let world = rig.world.as_ref().unwrap();
        for seed in 0..12u64 {
            let s = splitmix64(seed);
            let draw = move |i: usize| 2.0 * unit_from_hash(splitmix64(s ^ splitmix64(i as u64))) - 1.0;
            let m = measure_registration(world, &draw, 2000, 0, &ScanConfig::default()).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert!(m.fit.registration.rms_error_m < 0.6e-3, "seed {seed}: {}", m.fit.registration.rms_error_m);
        }
    }

    /// The step's residuals and inputs as a provenance (so the set validates them).
    fn provenance(outcome: &StepOutcome) -> Provenance {
        Provenance { created_utc: "2025-01-31T12:00:00Z".into(), software_version: "test".into(), source: CalibrationSource::Measured, inputs: outcome.inputs.clone(), residuals: outcome.residuals.clone() }
    }

    fn ctx<'a>(rig: &'a LoadedRig, params: &'a toml::Table, so_far: &'a CalibrationSet, attempt: u32) -> StepContext<'a> {
        StepContext { rig, camera: "cam0", attempt, seed: 99, params, so_far, threads: 2 }
    }

    /// Registration (default parameters) and kinematics (8 poses) on the twin rig: the
    /// checks pass, the table lands in a set that validates with the step's residuals in
    /// its provenance, and a redo draws new noise.
    #[test]
    fn registration_and_kinematics_fill_their_tables_and_a_redo_draws_anew() {
        let rig = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap();
        let so_far = crate::wizard::test_support::empty_set();
        let none = toml::Table::new();
        let few_poses: toml::Table = toml::from_str("poses = 8").unwrap();

        let first = registration(&ctx(&rig, &none, &so_far, 0)).unwrap();
        assert!(first.passes(), "{:?}", first.checks);
        let mut set = CalibrationSet::new("twin", provenance(&first));
        (first.apply)(&mut set);
        let table = set.mesh_registration.clone().expect("the registration table");
        assert!(table.mesh_sha256.is_some());
        set.validate().unwrap();
        let redo = registration(&ctx(&rig, &none, &so_far, 1)).unwrap();
        assert!(redo.passes(), "{:?}", redo.checks);
        assert_ne!(first.residuals, redo.residuals);
        let mut again = CalibrationSet::new("twin", provenance(&redo));
        (redo.apply)(&mut again);
        assert_ne!(again.mesh_registration.unwrap().board_from_mesh, table.board_from_mesh);

        let k0 = kinematics(&ctx(&rig, &few_poses, &so_far, 0)).unwrap();
        assert!(k0.passes(), "{:?}", k0.checks);
        assert!(k0.preview.as_ref().is_some_and(|p| p.grey.len() == (p.width_px * p.height_px) as usize && p.grey.iter().all(|v| (0.0..=1.0).contains(v))));
        let mut set = CalibrationSet::new("twin", provenance(&k0));
        (k0.apply)(&mut set);
        let pan_tilt = set.pan_tilt.clone().expect("the pan/tilt table");
        set.validate().unwrap();
        let k1 = kinematics(&ctx(&rig, &few_poses, &so_far, 1)).unwrap();
        assert!(k1.passes(), "{:?}", k1.checks);
        let mut again = CalibrationSet::new("twin", provenance(&k1));
        (k1.apply)(&mut again);
        assert_ne!(again.pan_tilt.unwrap(), pan_tilt);

        // The steps file's rule (StepId::param_value): a misspelt parameter is refused
        // when the file is read, a value below the least one there and here alike.
        assert!(StepId::Kinematics.param_value("pose", Some(&toml::Value::Integer(8))).unwrap_err().contains("`pose`"));
        let too_few: toml::Table = toml::from_str("poses = 2").unwrap();
        assert!(kinematics(&ctx(&rig, &too_few, &so_far, 0)).err().unwrap().contains("at least 6"));
    }
}
