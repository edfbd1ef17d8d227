//! Mesh registration (issue #6) on the twin rig: the capture's copy of the object (the
//! scan copy, `[world.object.scan]`: noisy, decimated, placed off by `offset_m`) aligned
//! by `vilcap_calibrate::register_scan` to a scan of the object on the board — points on
//! the TRUE surface in the board frame, with 0.1 mm of noise along the normal, and the
//! board around it — from the nominal placement. The true `board_from_mesh` undoes the
//! copy's offset; the figures are how far the fit is from it. `measure_registration`
//! (the scan and the fit, with the noise draws given) is the wizard's registration step
//! too.

use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use crate::bench::figure::{Bound, Figure, Kind};
use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use vilcap_calibrate::{register_marked_points, register_scan, RegistrationFit, ScanConfig, MIN_MARKED_POINTS};
use vilcap_scene::world::World;
use vilcap_scene::LoadedRig;

pub const SCAN_NOISE_M: f64 = 1e-4;
pub const BOARD_POINTS: usize = 2000;
/// How far a marked point's measurement on the board is off, at most, along each axis.
pub const MARKED_NOISE_M: f64 = 2e-4;

/// The bench's scan noise: a fixed sequence in [−1, 1].
pub fn wobble(i: usize) -> f64 {
    ((i.wrapping_mul(2_654_435_761) % 10_007) as f64 / 10_007.0) * 2.0 - 1.0
}

/// A scan of the object on the board and the fit — nothing of the twin's truth.
/// Shared by the bench (`figures`) and the wizard.
pub struct RegistrationMeasurement {
    pub fit: RegistrationFit,
    /// Scan points: on the object, then on the board around it.
    pub scan_points: usize,
    pub object_points: usize,
    /// The capture's copy of the object (the mesh registered) and its content hash.
    pub mesh_vertices: usize,
    pub mesh_sha256: String,
    /// Where ICP started: the nominal placement, or the marked points' fit.
    pub start: Isometry3<f64>,
    /// The marked points' fit, when points were marked.
    pub marked: Option<RegistrationFit>,
}

/// Scans `world`'s object on the board (module doc; `draw(i)` in [−1, 1] the scan's i-th
/// noise draw, so the bench's figures are the same whatever draws a wizard takes) and
/// registers the scan copy to it by ICP. With `marked_points` ≥ `MIN_MARKED_POINTS`,
/// that many of the copy's vertices, spread over it, are also "measured" on the board
/// (the true surface there, `MARKED_NOISE_M` off each axis) and their fit is ICP's
/// start; otherwise it starts from the nominal placement. `config`: ICP's gate and
/// stopping rule.
pub fn measure_registration(world: &World, draw: &dyn Fn(usize) -> f64, board_points: usize, marked_points: usize, config: &ScanConfig) -> Result<RegistrationMeasurement, String> {
    let scan_spec = world.spec.object.scan.as_ref().ok_or("the rig's object has no [world.object.scan]: there is no capture copy to register")?;
    let truth_mesh = &world.object_mesh;
    let true_normals = truth_mesh.normals.clone().unwrap_or_else(|| truth_mesh.vertex_normals_area_weighted());
    let mut scan: Vec<Point3<f64>> = truth_mesh.positions_m.iter().zip(&true_normals).enumerate().map(|(i, (p, n))| Point3::from(*p) + Vector3::from(*n) * (SCAN_NOISE_M * draw(i))).collect();
    let object_points = scan.len();
    for i in 0..board_points {
        scan.push(Point3::new(0.12 * draw(2 * i + 7), 0.09 * draw(2 * i + 8), 0.0));
    }
    let copy = world.scan_mesh().map_err(|e| e.to_string())?;
    let normals = copy.normals.clone().unwrap_or_else(|| copy.vertex_normals_area_weighted());
    let vertices: Vec<Point3<f64>> = copy.positions_m.iter().map(|p| Point3::from(*p)).collect();
    let unit: Vec<Vector3<f64>> = normals.iter().map(|n| Vector3::from(*n)).collect();
    let mesh_sha256 = copy.content_hash().0;
    let marked = if marked_points >= MIN_MARKED_POINTS {
        // Simulated: the copy's vertices where the true placement puts them on the board.
        let o = scan_spec.offset_m;
        let board_from_copy = Isometry3::translation(-o[0], -o[1], -o[2]);
        let picked: Vec<Point3<f64>> = (0..marked_points).map(|k| vertices[k * vertices.len() / marked_points]).collect();
        let measured: Vec<Point3<f64>> = picked.iter().enumerate().map(|(k, p)| board_from_copy * p + Vector3::new(draw(3 * k + 101), draw(3 * k + 102), draw(3 * k + 103)) * MARKED_NOISE_M).collect();
        Some(register_marked_points(&picked, &measured, Some(mesh_sha256.clone())).map_err(|e| e.to_string())?)
    } else if marked_points > 0 {
        return Err(format!("{marked_points} marked points: a registration needs at least {MIN_MARKED_POINTS}"));
    } else {
        None
    };
    let start = marked.as_ref().map_or_else(Isometry3::identity, |m| m.registration.board_from_mesh());
    let fit = register_scan(&vertices, &unit, &scan, &start, config, Some(mesh_sha256.clone())).map_err(|e| e.to_string())?;
    Ok(RegistrationMeasurement { fit, scan_points: scan.len(), object_points, mesh_vertices: vertices.len(), mesh_sha256, start, marked })
}

pub fn figures(accuracy: bool, _timing: bool) -> Result<Vec<Figure>, String> {
    if !accuracy {
        return Ok(Vec::new());
    }
    let rig = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    let world = rig.world.as_ref().ok_or("the twin rig has no [world]")?;
    let scan_spec = world.spec.object.scan.as_ref().ok_or("the twin rig's object has no [world.object.scan]")?;
    let fit = measure_registration(world, &wobble, BOARD_POINTS, 0, &ScanConfig::default())?.fit;
    let o = scan_spec.offset_m;
    let truth = Isometry3::from_parts(Translation3::new(-o[0], -o[1], -o[2]), nalgebra::UnitQuaternion::identity());
    let d = truth.inverse() * fit.registration.board_from_mesh();
    let a = Kind::Accuracy;
    Ok(vec![
        Figure::new("registration_centre_error_mm", d.translation.vector.norm() * 1e3, "mm", Bound::Reported, a),
        Figure::new("registration_rotation_error_deg", d.rotation.angle().to_degrees(), "deg", Bound::Reported, a),
        Figure::new("registration_rms_mm", fit.registration.rms_error_m * 1e3, "mm", Bound::Reported, a),
        Figure::new("registration_offset_mm", Vector3::from(o).norm() * 1e3, "mm", Bound::Reported, a),
        Figure::new("registration_inliers", fit.inliers as f64, "points", Bound::Reported, a),
    ])
}
