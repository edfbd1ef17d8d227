//! Camera intrinsics and lens distortion, in OpenCV / ROS camera_info conventions: optical
//! frame z forward, x right, y down; pixel (0, 0) is the centre of the top-left pixel;
//! coefficients in OpenCV order. `camera_from_world` is the camera's extrinsic pose.

use super::error::{all_finite, check_version, positive, Fault};
use super::pose::Pose;
use nalgebra::{Isometry3, Matrix3, Point2, Point3};
use serde::{Deserialize, Serialize};

pub const INTRINSICS_FORMAT_VERSION: u32 = 1;

/// ROS `distortion_model` names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistortionModel {
    /// `[k1, k2, p1, p2, k3]`.
    PlumbBob,
    /// `[k1, k2, p1, p2, k3, k4, k5, k6]`.
    RationalPolynomial,
}

impl DistortionModel {
    pub fn coefficient_count(self) -> usize {
        match self {
            DistortionModel::PlumbBob => 5,
            DistortionModel::RationalPolynomial => 8,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsics {
    pub format_version: u32,
    pub image_width_px: u32,
    pub image_height_px: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    pub distortion_model: DistortionModel,
    pub distortion_coefficients: Vec<f64>,
    pub camera_from_world: Pose,
}

impl CameraIntrinsics {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, INTRINSICS_FORMAT_VERSION, "intrinsics")?;
        if self.image_width_px == 0 || self.image_height_px == 0 {
            return Err(Fault::invalid("image_width_px", "image size must be positive"));
        }
        positive("fx_px", self.fx_px)?;
        positive("fy_px", self.fy_px)?;
        all_finite("cx_px", &[self.cx_px])?;
        all_finite("cy_px", &[self.cy_px])?;
        let want = self.distortion_model.coefficient_count();
        if self.distortion_coefficients.len() != want {
            return Err(Fault::invalid(
                "distortion_coefficients",
                format!("{:?} takes {want} coefficients, found {}", self.distortion_model, self.distortion_coefficients.len()),
            ));
        }
        all_finite("distortion_coefficients", &self.distortion_coefficients)?;
        self.camera_from_world.validate().map_err(|f| f.under("camera_from_world"))
    }

    /// The ROS `camera_matrix` K.
    pub fn camera_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx_px, 0.0, self.cx_px, 0.0, self.fy_px, self.cy_px, 0.0, 0.0, 1.0)
    }

    pub fn camera_from_world(&self) -> Isometry3<f64> {
        self.camera_from_world.to_isometry()
    }

    /// Pixel of a point in the camera frame, with distortion (OpenCV `projectPoints`);
    /// `None` behind the camera.
    pub fn project(&self, point_camera_m: &Point3<f64>) -> Option<Point2<f64>> {
        if !(point_camera_m.z > 0.0) {
            return None;
        }
        let (x, y) = (point_camera_m.x / point_camera_m.z, point_camera_m.y / point_camera_m.z);
        let c = &self.distortion_coefficients;
        let k = |i: usize| c.get(i).copied().unwrap_or(0.0);
        let r2 = x * x + y * y;
        let (r4, r6) = (r2 * r2, r2 * r2 * r2);
        let radial = (1.0 + k(0) * r2 + k(1) * r4 + k(4) * r6) / (1.0 + k(5) * r2 + k(6) * r4 + k(7) * r6);
        let (p1, p2) = (k(2), k(3));
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        Some(Point2::new(self.fx_px * xd + self.cx_px, self.fy_px * yd + self.cy_px))
    }
}
