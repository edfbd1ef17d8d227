//! [coverage_*] (reported): how the default twin rig lights its object at the demo's
//! poses. At each pose the screen's window is rasterised as the object's reference
//! point sees it (`windows::rasterise_window`, occluders included) and given to the
//! one camera position the rig has (`assign_directions`); then at sampled vertices of
//! the object's scan copy (in the board frame, with their normals)
//! `windows::point_coverage` measures, over each point's upper hemisphere, what no
//! window lights (the hole), what two or more light (the overlap), the gaps between
//! windows (parallax strips) and the cosine-weighted lit share.
//!
//! A point's hole is mostly the directions no screen covers from it (one window is
//! about 0.87 sr of a 2π sr hemisphere): a pose lights one window, and the SLF is
//! built from many poses. With one camera position nothing overlaps; a rig with
//! several reports its strips here.
//!
//! The poses are the demo's, not the planner's (`plan_views`): the planner refuses
//! every view of this rig because its camera, below the screen looking up, sees the
//! board's underside (tags 115–136° from facing it), while the twin's kinematics need
//! no tags.

use crate::bench::figure::{Bound, Figure, Kind};
use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use nalgebra::{Point3, Vector3};
use vilcap_illumination::windows::{assign_directions, point_coverage, rasterise_window, CubeMap, LitShot, PlanRig, SurfacePoint};
use vilcap_scene::rig::LoadedRig;

/// Texels per cube-map face edge (about 1.4°): 24 576 directions per point, each traced
/// to the screen; coarser than the planner's 128 to keep the bench quick in debug.
const FACE_TEXELS: usize = 64;
/// Surface points sampled from the scan copy's vertices (evenly by index).
const POINTS: usize = 24;
/// The demo's poses (pan, tilt) in degrees: its grid, pan −90…90 by 45 at tilt 0 and 20.
const POSES_DEG: [(f64, f64); 10] =
    [(-90.0, 0.0), (-45.0, 0.0), (0.0, 0.0), (45.0, 0.0), (90.0, 0.0), (-90.0, 20.0), (-45.0, 20.0), (0.0, 20.0), (45.0, 20.0), (90.0, 20.0)];

pub fn figures() -> Result<Vec<Figure>, String> {
    let loaded = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    let world = loaded.world.as_ref().ok_or("the twin rig has no [world]")?;
    let rig = PlanRig::from_world(&loaded.rig, world).map_err(|e| e.to_string())?;
    let map = CubeMap::new(FACE_TEXELS).map_err(|e| e.to_string())?;
    let mesh = world.scan_mesh().map_err(|e| format!("the object's scan copy: {e}"))?;
    let normals = mesh.normals.clone().unwrap_or_else(|| mesh.vertex_normals_area_weighted());
    let step = (mesh.positions_m.len() / POINTS).max(1);
    let points: Vec<SurfacePoint> = (0..mesh.positions_m.len())
        .step_by(step)
        .take(POINTS)
        .map(|i| SurfacePoint { position_board_m: Point3::from(mesh.positions_m[i]), normal_board: Vector3::from(normals[i]) })
        .collect();

    let (mut hole, mut overlap, mut strip, mut lit_share) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut window_sr = Vec::new();
    for (pan_deg, tilt_deg) in POSES_DEG {
        let world_from_board = rig.kinematics.world_from_board(pan_deg.to_radians(), tilt_deg.to_radians());
        let window = rasterise_window(&map, &rig.scene, &world_from_board);
        let directions = assign_directions(&map, &[window], None).map_err(|e| e.to_string())?.directions_for(0);
        window_sr.push(directions.solid_angle_sr(&map));
        let shots = [LitShot { world_from_board, directions: &directions }];
        for p in &points {
            let c = point_coverage(&map, &rig.scene, &shots, p).map_err(|e| e.to_string())?;
            hole.push(c.hole_sr);
            overlap.push(c.overlap_sr);
            strip.push(c.unlit_strip_sr);
            lit_share.push(c.cosine_weighted_lit_fraction);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let reported = |name: &str, value: f64, unit: &str| Figure::new(name, value, unit, Bound::Reported, Kind::Accuracy);
    Ok(vec![
        reported("coverage_camera_positions", rig.cameras.len() as f64, "positions"),
        reported("coverage_poses", POSES_DEG.len() as f64, "poses"),
        reported("coverage_window_sr_at_reference_mean", mean(&window_sr), "sr"),
        reported("coverage_surface_points", points.len() as f64, "points"),
        reported("coverage_hole_sr_mean", mean(&hole), "sr"),
        reported("coverage_hole_sr_max", max(&hole), "sr"),
        reported("coverage_overlap_sr_mean", mean(&overlap), "sr"),
        reported("coverage_overlap_sr_max", max(&overlap), "sr"),
        reported("coverage_unlit_strip_sr_max", max(&strip), "sr"),
        reported("coverage_cosine_lit_fraction_mean", mean(&lit_share), "ratio"),
    ])
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_demo_poses_light_part_of_each_hemisphere_and_one_position_overlaps_nothing() {
        let figures = super::figures().unwrap();
        let value = |name: &str| figures.iter().find(|f| f.name == name).unwrap_or_else(|| panic!("{name}")).value;
        // A window of the 1.22 × 0.91 m screen, seen from about a metre, cut by the
        // projector's beam and the bodies in the way.
        let window = value("coverage_window_sr_at_reference_mean");
        assert!(window > 0.3 && window < 0.8695 * 1.01, "{window}");
        let hemisphere = 2.0 * std::f64::consts::PI;
        let hole = value("coverage_hole_sr_mean");
        assert!(hole > hemisphere - 0.8695 * 1.5 && hole < hemisphere, "{hole}");
        assert!(value("coverage_hole_sr_max") <= hemisphere + 1e-9);
        assert_eq!(value("coverage_overlap_sr_max"), 0.0);
        let share = value("coverage_cosine_lit_fraction_mean");
        assert!(share > 0.0 && share < 0.5, "{share}");
    }
}
