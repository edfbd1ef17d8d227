use crate::{register_marked_points, register_scan, CalibrateError, ScanConfig};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vilcap_scene::mesh::builtin::default_object;

fn truth() -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(0.0012, -0.0007, 0.0503), UnitQuaternion::from_euler_angles(0.02, -0.015, 0.4))
}

/// A deterministic number in [−1, 1).
fn wobble(i: usize) -> f64 {
    ((i.wrapping_mul(2_654_435_761) % 10_007) as f64 / 10_007.0) * 2.0 - 1.0
}

fn errors(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let d = a.inverse() * b;
    (d.rotation.angle().to_degrees(), d.translation.vector.norm() * 1e3)
}

#[test]
fn marked_points_give_the_mesh_s_pose_on_the_board() {
    let mesh = default_object();
    let t = truth();
    let picks: Vec<usize> = (0..10).map(|k| k * mesh.positions_m.len() / 10).collect();
    let on_mesh: Vec<Point3<f64>> = picks.iter().map(|i| Point3::from(mesh.positions_m[*i])).collect();
    // Measured in B with 0.2 mm of noise per axis.
    let measured: Vec<Point3<f64>> = on_mesh.iter().enumerate().map(|(k, p)| t * p + Vector3::new(wobble(3 * k), wobble(3 * k + 1), wobble(3 * k + 2)) * 2e-4).collect();
    let fit = register_marked_points(&on_mesh, &measured, Some(format!("sha256:{}", "a".repeat(64)))).unwrap();
    let (deg, mm) = errors(&fit.registration.board_from_mesh(), &t);
    assert!(deg < 0.5 && mm < 0.2, "rotation {deg}°, centre {mm} mm");
    assert!(fit.registration.rms_error_m > 5e-5 && fit.registration.rms_error_m < 4e-4, "{}", fit.registration.rms_error_m);
    fit.registration.validate().unwrap();

    let exact: Vec<Point3<f64>> = on_mesh.iter().map(|p| t * p).collect();
    let fit = register_marked_points(&on_mesh, &exact, None).unwrap();
    let (deg, mm) = errors(&fit.registration.board_from_mesh(), &t);
    assert!(deg < 1e-9 && mm < 1e-9, "exact points: {deg}°, {mm} mm");
}

#[test]
fn a_scan_of_the_board_aligns_the_mesh_from_a_rough_start() {
    let mesh = default_object();
    let normals = mesh.normals.clone().unwrap();
    let vertices: Vec<Point3<f64>> = mesh.positions_m.iter().map(|p| Point3::from(*p)).collect();
    let unit: Vec<Vector3<f64>> = normals.iter().map(|n| Vector3::from(*n)).collect();
    let t = truth();
    // The scan: every third vertex's point, 0.1 mm of noise along its normal, seen in B;
    // and the board around the object, which the gate must keep out.
    let mut scan: Vec<Point3<f64>> = (0..vertices.len()).step_by(3).map(|i| t * (vertices[i] + unit[i] * (1e-4 * wobble(i)))).collect();
    for i in 0..400 {
        scan.push(Point3::new(0.1 * wobble(2 * i), 0.1 * wobble(2 * i + 1), 0.0));
    }
    let start = Isometry3::from_parts(Translation3::new(0.002, 0.001, -0.0015), UnitQuaternion::from_euler_angles(0.03, 0.0, -0.02)) * t;
    let fit = register_scan(&vertices, &unit, &scan, &start, &ScanConfig::default(), None).unwrap();
    let (deg, mm) = errors(&fit.registration.board_from_mesh(), &t);
    assert!(deg < 0.05 && mm < 0.05, "rotation {deg}°, centre {mm} mm after {} rounds", fit.rounds);
    assert!(fit.registration.rms_error_m < 1.5e-4, "{}", fit.registration.rms_error_m);
    assert!(fit.inliers < scan.len(), "the board's points are gated out");
}

#[test]
fn degenerate_registrations_are_refused() {
    let line: Vec<Point3<f64>> = (0..5).map(|i| Point3::new(i as f64 * 0.01, 0.0, 0.0)).collect();
    assert!(matches!(register_marked_points(&line, &line, None), Err(CalibrateError::DegenerateGeometry { .. })));
    assert!(matches!(register_marked_points(&line[..2], &line[..2], None), Err(CalibrateError::TooFewSamples { .. })));
    assert!(register_marked_points(&line, &line[..4], None).is_err());
    let mesh = default_object();
    let vertices: Vec<Point3<f64>> = mesh.positions_m.iter().map(|p| Point3::from(*p)).collect();
    let unit: Vec<Vector3<f64>> = mesh.normals.unwrap().iter().map(|n| Vector3::from(*n)).collect();
    let far: Vec<Point3<f64>> = vertices.iter().map(|p| p + Vector3::new(1.0, 0.0, 0.0)).collect();
    let err = register_scan(&vertices, &unit, &far, &Isometry3::identity(), &ScanConfig::default(), None).unwrap_err();
    assert!(err.to_string().contains("start nearer"), "{err}");
}
