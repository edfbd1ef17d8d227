//! Calibration: every number the model in `image-formation.md` needs, in one file per
//! rig (TOML, plus EXR sidecars for dense maps). The twin writes its true values here
//! (`source = "twin-truth"`); later the calibration suite writes measured ones in the
//! same types. The rig file names the TOML by its sha256, and the TOML names each
//! sidecar by its sha256, so one hash pins everything.
//!
//! Conventions: SI units named in every key (`fx_px`, `exposure_secs`,
//! `electrons_per_count`); radians; transforms `<to>_from_<from>` (`p_to = R p_from + t`);
//! camera frames as OpenCV / ROS (z forward, x right, y down, pixel centres at integers).
//! Every table carries its own `format_version`.

// `!(x > 0.0)` is how these checks refuse NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod black;
mod dark;
mod error;
mod flat;
mod intrinsics;
mod io;
mod kinematics;
mod locate;
mod matrix;
mod parse;
mod photon;
mod pose;
mod projector;
mod provenance;
mod regions;
mod registration;
mod response;
mod rig_match;
mod screen;
mod set;
mod sidecar;
mod undistort;

#[cfg(test)]
mod tests;

pub use black::{BlackLevel, BLACK_LEVEL_CHANNELS, BLACK_LEVEL_FORMAT_VERSION};
pub use dark::{DarkModel, DARK_FORMAT_VERSION};
pub use error::{CalibrationError, Fault, Segment};
pub use flat::{FlatField, FLAT_FIELD_CHANNELS, FLAT_FIELD_FORMAT_VERSION};
pub use intrinsics::{CameraIntrinsics, DistortionModel, INTRINSICS_FORMAT_VERSION};
pub use io::SavedCalibration;
pub use kinematics::{PanTiltKinematics, KINEMATICS_FORMAT_VERSION};
pub use matrix::{condition_number, ColourTransform, Mixing, COLOUR_FORMAT_VERSION, MAX_CONDITION_NUMBER, MIXING_FORMAT_VERSION};
pub use photon::{PhotonTransfer, PHOTON_TRANSFER_FORMAT_VERSION};
pub use pose::Pose;
pub use projector::{Channel, Drive, ProjectorResponse, DRIVE_LEVELS, PROJECTOR_RESPONSE_FORMAT_VERSION};
pub use provenance::{CalibrationSource, Provenance, RESIDUAL_UNITS};
pub use regions::{RegionScales, REGION_SCALES_FORMAT_VERSION};
pub use registration::{MeshRegistration, REGISTRATION_FORMAT_VERSION};
pub use response::{CameraResponse, ResponseModel, RESPONSE_FORMAT_VERSION};
pub use screen::{Fold, ScreenGeometry, ScreenPlane, SCREEN_FORMAT_VERSION, SCREEN_MAP_CHANNELS};
pub use set::{CalibrationSet, CameraCalibration, SetSource, CALIBRATION_FORMAT_VERSION, LEGACY_FORMAT_VERSION};
pub use sidecar::{MapImage, SidecarMap};
pub use undistort::{UndistortError, UNDISTORT_TOLERANCE_PX};
