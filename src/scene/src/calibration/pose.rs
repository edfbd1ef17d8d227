//! A rigid transform as written in a calibration file. Named `<to>_from_<from>` where it
//! is used: `p_to = R p_from + t`. The rotation is a unit quaternion (Hamilton, active,
//! `[w, x, y, z]`); kept as written so a file round-trips bit for bit, normalised only
//! when turned into an `Isometry3`.

use super::error::{all_finite, Fault};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// How far from 1 a quaternion's norm may be: float noise, not a typo.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub rotation_wxyz: [f64; 4],
    pub translation_m: [f64; 3],
}

impl Pose {
    pub const IDENTITY: Pose = Pose { rotation_wxyz: [1.0, 0.0, 0.0, 0.0], translation_m: [0.0, 0.0, 0.0] };

    pub fn from_isometry(iso: &Isometry3<f64>) -> Pose {
        let q = iso.rotation.quaternion();
        let t = iso.translation.vector;
        Pose { rotation_wxyz: [q.w, q.i, q.j, q.k], translation_m: [t.x, t.y, t.z] }
    }

    pub fn to_isometry(&self) -> Isometry3<f64> {
        let [w, x, y, z] = self.rotation_wxyz;
        let [tx, ty, tz] = self.translation_m;
        Isometry3::from_parts(Translation3::new(tx, ty, tz), UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
    }

    pub fn validate(&self) -> Result<(), Fault> {
        all_finite("rotation_wxyz", &self.rotation_wxyz)?;
        all_finite("translation_m", &self.translation_m)?;
        let norm = self.rotation_wxyz.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(Fault::invalid("rotation_wxyz", format!("quaternion norm {norm} is not 1 (a rotation is a unit quaternion [w, x, y, z])")));
        }
        Ok(())
    }
}
