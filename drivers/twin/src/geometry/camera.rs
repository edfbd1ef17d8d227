//! A pinhole camera in the OpenCV optical frame (x right, y down, z forward), the
//! calibration module's convention: **pixel (0, 0) is the centre of the top-left pixel**,
//! so the pixel in column i, row j of an image has its centre at (x_px, y_px) = (i, j),
//! and `CameraIntrinsics::project` of a point on `ray_through_pixel(x, y)` returns
//! (x, y). No distortion: the twin's ground truth is rendered through an ideal lens.

use nalgebra::{Isometry3, Point3, Vector3};
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

use super::error::GeometryError;
use super::ray::Ray;

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub width_px: u32,
    pub height_px: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    /// `p_world = world_from_camera · p_camera`. For a ground-truth render "world" is
    /// the board frame B (the object's mesh frame).
    pub world_from_camera: Isometry3<f64>,
}

fn invalid(name: &'static str, value: impl ToString, reason: &str) -> GeometryError {
    GeometryError::InvalidCamera { name, value: value.to_string(), reason: reason.into() }
}

impl Camera {
    /// Checked: a non-empty image, positive finite focal lengths, a finite principal
    /// point and a finite pose.
    pub fn new(
        width_px: u32,
        height_px: u32,
        fx_px: f64,
        fy_px: f64,
        cx_px: f64,
        cy_px: f64,
        world_from_camera: Isometry3<f64>,
    ) -> Result<Camera, GeometryError> {
        if width_px == 0 || height_px == 0 {
            return Err(invalid("width_px × height_px", format!("{width_px}×{height_px}"), "image must not be empty"));
        }
        for (name, f) in [("fx_px", fx_px), ("fy_px", fy_px)] {
            if !(f.is_finite() && f > 0.0) {
                return Err(invalid(name, f, "focal length must be positive and finite"));
            }
        }
        for (name, c) in [("cx_px", cx_px), ("cy_px", cy_px)] {
            if !c.is_finite() {
                return Err(invalid(name, c, "principal point must be finite"));
            }
        }
        let h = world_from_camera.to_homogeneous();
        if !h.iter().all(|x| x.is_finite()) {
            return Err(invalid("world_from_camera", format!("{h:?}"), "pose must be finite"));
        }
        Ok(Camera { width_px, height_px, fx_px, fy_px, cx_px, cy_px, world_from_camera })
    }

    /// A camera at `eye_m` looking at `target_m`, image "up" as close to `up` as the view
    /// allows, with a vertical field of view `fov_y_rad`, square pixels and the principal
    /// point at the image centre ((w − 1)/2, (h − 1)/2 with centres at integers).
    pub fn look_at(
        width_px: u32,
        height_px: u32,
        fov_y_rad: f64,
        eye_m: [f64; 3],
        target_m: [f64; 3],
        up: [f64; 3],
    ) -> Result<Camera, GeometryError> {
        if !(fov_y_rad > 0.0 && fov_y_rad < std::f64::consts::PI) {
            return Err(invalid("fov_y_rad", fov_y_rad, "must be in (0, π)"));
        }
        let forward = Vector3::from(target_m) - Vector3::from(eye_m);
        let z = forward.try_normalize(1e-300).ok_or_else(|| invalid("target_m", format!("{target_m:?}"), "equals eye_m"))?;
        // y (down) is −up made orthogonal to the view; x = y × z completes a right-handed frame.
        let y = (-Vector3::from(up) + z * Vector3::from(up).dot(&z))
            .try_normalize(1e-12)
            .ok_or_else(|| invalid("up", format!("{up:?}"), "is parallel to the view direction"))?;
        let x = y.cross(&z);
        let rot = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
        let world_from_camera = Isometry3::from_parts(
            nalgebra::Translation3::from(Vector3::from(eye_m)),
            nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
        );
        let f_px = 0.5 * height_px as f64 / (0.5 * fov_y_rad).tan();
        let (cx, cy) = ((width_px as f64 - 1.0) / 2.0, (height_px as f64 - 1.0) / 2.0);
        Camera::new(width_px, height_px, f_px, f_px, cx, cy, world_from_camera)
    }

    /// From calibration intrinsics. Refuses a lens with non-zero distortion (this
    /// camera is a pinhole; a distorted ground truth would hide the lens in the answer).
    pub fn from_intrinsics(k: &CameraIntrinsics) -> Result<Camera, GeometryError> {
        if k.distortion_coefficients.iter().any(|&c| c != 0.0) {
            return Err(invalid("distortion_coefficients", format!("{:?}", k.distortion_coefficients), "a pinhole camera has none"));
        }
        Camera::new(
            k.image_width_px,
            k.image_height_px,
            k.fx_px,
            k.fy_px,
            k.cx_px,
            k.cy_px,
            k.camera_from_world().inverse(),
        )
    }

    /// The calibration type for this camera (no distortion).
    pub fn intrinsics(&self) -> CameraIntrinsics {
        CameraIntrinsics {
            format_version: INTRINSICS_FORMAT_VERSION,
            image_width_px: self.width_px,
            image_height_px: self.height_px,
            fx_px: self.fx_px,
            fy_px: self.fy_px,
            cx_px: self.cx_px,
            cy_px: self.cy_px,
            distortion_model: DistortionModel::PlumbBob,
            distortion_coefficients: vec![0.0; 5],
            camera_from_world: Pose::from_isometry(&self.world_from_camera.inverse()),
        }
    }

    /// The eye, in the world frame.
    pub fn centre_m(&self) -> [f64; 3] {
        let t = self.world_from_camera.translation.vector;
        [t.x, t.y, t.z]
    }

    /// The ray from the eye through image point (x_px, y_px), in the world frame.
    /// (cx_px, cy_px) gives the optical axis (camera +z).
    pub fn ray_through_pixel(&self, x_px: f64, y_px: f64) -> Result<Ray, GeometryError> {
        let d_camera = Vector3::new((x_px - self.cx_px) / self.fx_px, (y_px - self.cy_px) / self.fy_px, 1.0);
        let d = self.world_from_camera.rotation * d_camera;
        Ray::new(self.centre_m(), [d.x, d.y, d.z])
    }

    /// The image point of a world point (`None` behind the camera).
    pub fn project(&self, p_world_m: [f64; 3]) -> Option<[f64; 2]> {
        let p = self.world_from_camera.inverse_transform_point(&Point3::from(p_world_m));
        if !(p.z > 0.0) {
            return None;
        }
        Some([self.fx_px * p.x / p.z + self.cx_px, self.fy_px * p.y / p.z + self.cy_px])
    }
}
