//! Mesh registration (issue #6) on the twin rig: the capture's copy of the object (the
//! scan copy, `[world.object.scan]`: noisy, decimated, placed off by `offset_m`) aligned
//! by `vilcap_calibrate::register_scan` to a scan of the object on the board — points on
//! the TRUE surface in the board frame, with 0.1 mm of noise along the normal, and the
//! board around it — from the nominal placement. The true `board_from_mesh` undoes the
//! copy's offset; the figures are how far the fit is from it.

use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use crate::bench::figure::{Bound, Figure, Kind};
use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use vilcap_calibrate::{register_scan, ScanConfig};
use vilcap_scene::LoadedRig;

const SCAN_NOISE_M: f64 = 1e-4;
const BOARD_POINTS: usize = 2000;

fn wobble(i: usize) -> f64 {
    ((i.wrapping_mul(2_654_435_761) % 10_007) as f64 / 10_007.0) * 2.0 - 1.0
}

pub fn figures(accuracy: bool, _timing: bool) -> Result<Vec<Figure>, String> {
    if !accuracy {
        return Ok(Vec::new());
    }
    let rig = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    let world = rig.world.as_ref().ok_or("the twin rig has no [world]")?;
    let scan_spec = world.spec.object.scan.as_ref().ok_or("the twin rig's object has no [world.object.scan]")?;
    let truth_mesh = &world.object_mesh;
    let true_normals = truth_mesh.normals.clone().unwrap_or_else(|| truth_mesh.vertex_normals_area_weighted());
    let mut scan: Vec<Point3<f64>> = truth_mesh
        .positions_m
        .iter()
        .zip(&true_normals)
        .enumerate()
        .map(|(i, (p, n))| Point3::from(*p) + Vector3::from(*n) * (SCAN_NOISE_M * wobble(i)))
        .collect();
    for i in 0..BOARD_POINTS {
        scan.push(Point3::new(0.12 * wobble(2 * i + 7), 0.09 * wobble(2 * i + 8), 0.0));
    }
    let copy = world.scan_mesh().map_err(|e| e.to_string())?;
    let normals = copy.normals.clone().unwrap_or_else(|| copy.vertex_normals_area_weighted());
    let vertices: Vec<Point3<f64>> = copy.positions_m.iter().map(|p| Point3::from(*p)).collect();
    let unit: Vec<Vector3<f64>> = normals.iter().map(|n| Vector3::from(*n)).collect();
    let fit = register_scan(&vertices, &unit, &scan, &Isometry3::identity(), &ScanConfig::default(), None).map_err(|e| e.to_string())?;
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
