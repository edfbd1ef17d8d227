//! The two 3 × 3 colour matrices: `M` (projector primaries' response to camera RGB) and
//! `C_{cam←probe}`. Both are inverted on the way to the projector, so both must be well
//! conditioned: a near-singular matrix turns small probe values into huge drives.
//! Rows are output channels, written row by row.

use super::error::{check_version, Fault};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

pub const MIXING_FORMAT_VERSION: u32 = 1;
pub const COLOUR_FORMAT_VERSION: u32 = 1;
/// Above this 2-norm condition number a colour matrix is refused.
pub const MAX_CONDITION_NUMBER: f64 = 1.0e6;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mixing {
    pub format_version: u32,
    /// Camera linear counts per second (pixel with `V = 1`) per unit projector response.
    pub camera_from_projector: [[f64; 3]; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColourTransform {
    pub format_version: u32,
    pub camera_from_probe: [[f64; 3]; 3],
}

pub fn to_matrix(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

/// 2-norm condition number (∞ for a singular matrix).
pub fn condition_number(m: &Matrix3<f64>) -> f64 {
    let s = m.singular_values();
    let (max, min) = (s.max(), s.min());
    if min > 0.0 { max / min } else { f64::INFINITY }
}

fn check_matrix(key: &str, rows: &[[f64; 3]; 3]) -> Result<Matrix3<f64>, Fault> {
    if rows.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Fault::invalid(key, "every entry must be a finite number"));
    }
    let m = to_matrix(rows);
    let cond = condition_number(&m);
    if !(cond <= MAX_CONDITION_NUMBER) {
        return Err(Fault::invalid(key, format!("matrix is singular or nearly so (condition number {cond:e} > {MAX_CONDITION_NUMBER:e})")));
    }
    Ok(m)
}

impl Mixing {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, MIXING_FORMAT_VERSION, "mixing")?;
        check_matrix("camera_from_projector", &self.camera_from_projector).map(|_| ())
    }
    pub fn matrix(&self) -> Matrix3<f64> {
        to_matrix(&self.camera_from_projector)
    }
    /// `M⁻¹`; `None` only for a matrix that failed `validate`.
    pub fn projector_from_camera(&self) -> Option<Matrix3<f64>> {
        self.matrix().try_inverse()
    }
}

impl ColourTransform {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, COLOUR_FORMAT_VERSION, "colour transform")?;
        check_matrix("camera_from_probe", &self.camera_from_probe).map(|_| ())
    }
    pub fn matrix(&self) -> Matrix3<f64> {
        to_matrix(&self.camera_from_probe)
    }
}
