//! A planar screen centred in front of the object, as calibrated geometry: the
//! reference rig of the design note's window numbers, and the tests' and bench's screen.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use vilcap_scene::calibration::{Pose, ScreenGeometry, ScreenPlane, SCREEN_FORMAT_VERSION};

/// A `width_m × height_m` screen whose centre is `distance_m` along +y from the origin,
/// facing it, seen by a `width_px × height_px` projector that fills it exactly (pixel
/// centres at integer coordinates; image rows go up the screen, +z).
pub fn centred_screen(width_px: u32, height_px: u32, width_m: f64, height_m: f64, distance_m: f64) -> ScreenGeometry {
    let (sx, sy) = (width_m / f64::from(width_px), height_m / f64::from(height_px));
    let (cx, cy) = ((f64::from(width_px) - 1.0) / 2.0, (f64::from(height_px) - 1.0) / 2.0);
    // Plane x = world +x, plane y = world +z, plane z (toward the object) = world −y.
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[Vector3::x(), Vector3::z(), -Vector3::y()]));
    let world_from_plane = Isometry3::from_parts(Translation3::new(0.0, distance_m, 0.0), UnitQuaternion::from_rotation_matrix(&rot));
    ScreenGeometry {
        format_version: SCREEN_FORMAT_VERSION,
        projector_width_px: width_px,
        projector_height_px: height_px,
        planes: vec![ScreenPlane {
            world_from_plane: Pose::from_isometry(&world_from_plane),
            plane_m_from_projector_px: Some([[sx, 0.0, -sx * cx], [0.0, sy, -sy * cy], [0.0, 0.0, 1.0]]),
        }],
        fold: None,
        dense_map: None,
    }
}
