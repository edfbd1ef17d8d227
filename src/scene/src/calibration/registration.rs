//! Mesh registration: where the object's mesh sits on the board, and how well the fit
//! that found it agreed with the data (RMS point distance).

use super::error::{check_version, Fault};
use super::pose::Pose;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

pub const REGISTRATION_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshRegistration {
    pub format_version: u32,
    pub board_from_mesh: Pose,
    pub rms_error_m: f64,
    /// The mesh file's content hash, so a registration is not used with another mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_sha256: Option<String>,
}

impl MeshRegistration {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, REGISTRATION_FORMAT_VERSION, "mesh registration")?;
        self.board_from_mesh.validate().map_err(|f| f.under("board_from_mesh"))?;
        if !(self.rms_error_m.is_finite() && self.rms_error_m >= 0.0) {
            return Err(Fault::invalid("rms_error_m", "an RMS error is finite and not negative"));
        }
        if let Some(h) = &self.mesh_sha256 {
            if !h.strip_prefix("sha256:").is_some_and(|x| x.len() == 64 && x.bytes().all(|b| b.is_ascii_hexdigit())) {
                return Err(Fault::invalid("mesh_sha256", "write `sha256:` and 64 hex digits"));
            }
        }
        Ok(())
    }

    pub fn board_from_mesh(&self) -> Isometry3<f64> {
        self.board_from_mesh.to_isometry()
    }
}
