use super::fixture::*;
use crate::calibration::*;
use nalgebra::Point3;

#[test]
fn dark_counts_use_measurements_inside_their_range_and_the_model_outside() {
    let d = camera("cam0", false).dark.unwrap();
    assert_eq!(d.dark_counts_at(0.01), 1.3);
    assert!((d.dark_counts_at(0.055) - 1.35).abs() < 1e-12);
    assert_eq!(d.dark_counts_at(2.0), 1.25 + 0.75 * 2.0);
}

#[test]
fn a_camera_response_table_inverts_and_must_increase() {
    let mut r = camera("cam0", false).response.unwrap();
    assert!((r.inverse(r.forward(50.0)) - 50.0).abs() < 1e-9);
    assert_eq!(r.forward(1e6), 4095.0, "clips above the table");
    r.response_counts[1] = 0.0;
    let f = r.validate().unwrap_err();
    assert_eq!(f.field(), "response_counts");
    assert!(f.reason.contains("strictly increasing"));
    assert!(CameraResponse::identity().validate().is_ok());
}

#[test]
fn projection_follows_opencv_with_zero_distortion() {
    let mut i = camera("cam0", false).intrinsics.unwrap();
    i.distortion_coefficients = vec![0.0; 8];
    let p = i.project(&Point3::new(0.1, -0.2, 2.0)).unwrap();
    assert!((p.x - (i.fx_px * 0.05 + i.cx_px)).abs() < 1e-9 && (p.y - (i.fy_px * -0.1 + i.cy_px)).abs() < 1e-9);
    assert!(i.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    i.distortion_model = DistortionModel::PlumbBob;
    assert_eq!(i.validate().unwrap_err().field(), "distortion_coefficients");
}
