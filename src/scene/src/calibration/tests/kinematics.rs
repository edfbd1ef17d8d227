use crate::calibration::*;
use nalgebra::{Point3, Vector3};
use std::f64::consts::FRAC_PI_2;

fn close(a: &Point3<f64>, b: &Point3<f64>) -> bool {
    (a - b).norm() < 1e-12
}

#[test]
fn zero_offsets_give_identity_at_zero() {
    let k = PanTiltKinematics::ideal();
    let iso = k.world_from_board(0.0, 0.0);
    assert!((iso.to_homogeneous() - nalgebra::Matrix4::identity()).norm() < 1e-15);
    assert_eq!(k.non_orthogonality_rad(), 0.0);
}

#[test]
fn pan_turns_about_the_pan_axis_line_right_handed() {
    let mut k = PanTiltKinematics::ideal();
    k.pan_axis_point_world_m = [1.0, 0.0, 0.0];
    let iso = k.world_from_board(FRAC_PI_2, 0.0);
    // A point on the pan axis stays; the board origin, 1 m from the axis along −x,
    // turns a quarter about +z: to (1, −1, 0).
    assert!(close(&(iso * Point3::new(1.0, 0.0, 5.0)), &Point3::new(1.0, 0.0, 5.0)));
    assert!(close(&(iso * Point3::origin()), &Point3::new(1.0, -1.0, 0.0)), "{}", iso * Point3::origin());
}

#[test]
fn tilt_turns_about_the_tilt_axis_in_the_board_frame_after_pan() {
    let k = PanTiltKinematics::ideal();
    // Tilt a quarter about the board's x: board y goes to world z.
    let iso = k.world_from_board(0.0, FRAC_PI_2);
    assert!((iso.rotation * Vector3::y() - Vector3::z()).norm() < 1e-12);
    // Pan a quarter too: the tilt axis (board x) now points along world y.
    let iso = k.world_from_board(FRAC_PI_2, FRAC_PI_2);
    assert!((iso.rotation * Vector3::x() - Vector3::y()).norm() < 1e-12);
    assert!((iso.rotation * Vector3::y() - Vector3::z()).norm() < 1e-12);
}

#[test]
fn encoder_offsets_are_subtracted() {
    let mut k = PanTiltKinematics::ideal();
    k.pan_encoder_offset_rad = 0.3;
    k.tilt_encoder_offset_rad = -0.2;
    let iso = k.world_from_board(0.3, -0.2);
    assert!((iso.to_homogeneous() - nalgebra::Matrix4::identity()).norm() < 1e-15);
}

#[test]
fn non_orthogonality_is_measured_from_the_axes() {
    let mut k = PanTiltKinematics::ideal();
    let e = 0.01f64;
    k.tilt_axis_direction_board = [e.cos(), 0.0, e.sin()];
    assert!((k.non_orthogonality_rad() - e).abs() < 1e-12);
    k.tilt_axis_direction_board = [0.0, 0.0, 1.0];
    assert_eq!(k.validate().unwrap_err().field(), "tilt_axis_direction_board");
}
