//! A calibration set: one file for a rig, every table optional (a calibration can be
//! partial while the suite is half done). Consumers ask for what they need with
//! `require_*` and get an error naming the missing table and the file.
//!
//! Versions: format_version 2 is this layout (a `[provenance]` table is required).
//! Format 1 is the placeholder the plain simulator shipped with (`format_version`,
//! `rig`, `kind` only); it still loads, as a set with no tables. To add tables to such a
//! file, write it as format 2 with provenance (the rig file must then name its new hash).

use super::black::BlackLevel;
use super::dark::DarkModel;
use super::error::{CalibrationError, Fault, Segment};
use super::flat::{FlatField, FLAT_FIELD_CHANNELS};
use super::intrinsics::CameraIntrinsics;
use super::kinematics::PanTiltKinematics;
use super::matrix::{ColourTransform, Mixing};
use super::photon::PhotonTransfer;
use super::projector::ProjectorResponse;
use super::provenance::Provenance;
use super::regions::RegionScales;
use super::registration::MeshRegistration;
use super::response::CameraResponse;
use super::screen::{ScreenGeometry, SCREEN_MAP_CHANNELS};
use super::sidecar::SidecarMap;
use super::black::BLACK_LEVEL_CHANNELS;
use crate::hash::ContentHash;
use crate::input_error::InputErrorKind;
use serde::{Deserialize, Serialize};

pub const CALIBRATION_FORMAT_VERSION: u32 = 2;
/// The plain simulator's placeholder: no tables, no provenance.
pub const LEGACY_FORMAT_VERSION: u32 = 1;

/// Where a set was read from. Not content: equality ignores it.
#[derive(Debug, Clone, Default)]
pub struct SetSource {
    /// The file, as named in errors; empty for a set built in memory.
    pub file: String,
    /// The hash of the file's bytes as read (what a rig file names).
    pub file_sha256: Option<ContentHash>,
}

impl PartialEq for SetSource {
    fn eq(&self, _: &SetSource) -> bool {
        true
    }
}

/// Everything calibrated for one camera of the rig (named as in the rig file). The
/// screen-light terms that are in camera RGB (`M`, `L_black`, `C`) are per camera too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraCalibration {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intrinsics: Option<CameraIntrinsics>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response: Option<CameraResponse>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dark: Option<DarkModel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub photon_transfer: Option<PhotonTransfer>,
    /// `V(u)`, at the camera's resolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flat_field: Option<FlatField>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mixing: Option<Mixing>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub black_level: Option<BlackLevel>,
    /// `C_{cam←probe}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colour: Option<ColourTransform>,
}

impl CameraCalibration {
    pub fn named(name: &str) -> CameraCalibration {
        CameraCalibration {
            name: name.to_string(),
            intrinsics: None,
            response: None,
            dark: None,
            photon_transfer: None,
            flat_field: None,
            mixing: None,
            black_level: None,
            colour: None,
        }
    }

    fn validate(&self) -> Result<(), Fault> {
        if self.name.is_empty() || !self.name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-') {
            return Err(Fault::invalid("name", format!("camera name `{}` must be letters, digits, `_` or `-`", self.name)));
        }
        fn check<T>(t: &Option<T>, key: &str, f: impl Fn(&T) -> Result<(), Fault>) -> Result<(), Fault> {
            t.as_ref().map_or(Ok(()), |t| f(t).map_err(|e| e.under(key)))
        }
        check(&self.intrinsics, "intrinsics", CameraIntrinsics::validate)?;
        check(&self.response, "response", CameraResponse::validate)?;
        check(&self.dark, "dark", DarkModel::validate)?;
        check(&self.photon_transfer, "photon_transfer", PhotonTransfer::validate)?;
        check(&self.flat_field, "flat_field", FlatField::validate)?;
        check(&self.mixing, "mixing", Mixing::validate)?;
        check(&self.black_level, "black_level", BlackLevel::validate)?;
        check(&self.colour, "colour", ColourTransform::validate)?;
        if let (Some(i), Some(f)) = (&self.intrinsics, &self.flat_field) {
            if (i.image_width_px, i.image_height_px) != (f.map.width_px, f.map.height_px) {
                return Err(Fault::new(InputErrorKind::Contradiction, "width_px", "flat field is not at the camera's image size").under("map").under("flat_field"));
            }
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSet {
    pub format_version: u32,
    /// The rig's name, as in its rig file.
    pub rig: String,
    /// Free-form label (the placeholder's `plain-simulator`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projector_response: Option<ProjectorResponse>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screen: Option<ScreenGeometry>,
    /// `G(p)`, at the projector's resolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screen_flat_field: Option<FlatField>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region_scales: Option<RegionScales>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pan_tilt: Option<PanTiltKinematics>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_registration: Option<MeshRegistration>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cameras: Vec<CameraCalibration>,
    #[serde(skip)]
    pub source: SetSource,
}

/// One sidecar map of a set: a stable role name (for its file name), where it sits in
/// the TOML, the channels its role has, and the map.
pub(crate) struct SidecarSlot<'a> {
    pub role: String,
    pub field: Vec<Segment>,
    pub channels: &'static [&'static str],
    pub map: &'a mut SidecarMap,
}

fn key(k: &str) -> Segment {
    Segment::Key(k.to_string())
}

impl CalibrationSet {
    /// An empty set in the current format.
    pub fn new(rig: &str, provenance: Provenance) -> CalibrationSet {
        CalibrationSet {
            format_version: CALIBRATION_FORMAT_VERSION,
            rig: rig.to_string(),
            kind: None,
            provenance: Some(provenance),
            projector_response: None,
            screen: None,
            screen_flat_field: None,
            region_scales: None,
            pan_tilt: None,
            mesh_registration: None,
            cameras: vec![],
            source: SetSource::default(),
        }
    }

    fn has_tables(&self) -> bool {
        self.projector_response.is_some()
            || self.screen.is_some()
            || self.screen_flat_field.is_some()
            || self.region_scales.is_some()
            || self.pan_tilt.is_some()
            || self.mesh_registration.is_some()
            || !self.cameras.is_empty()
    }

    pub fn validate(&self) -> Result<(), Fault> {
        match self.format_version {
            CALIBRATION_FORMAT_VERSION => match &self.provenance {
                None => return Err(Fault::new(InputErrorKind::MissingKey, "provenance", "a calibration says where it came from: add [provenance]")),
                Some(p) => p.validate().map_err(|f| f.under("provenance"))?,
            },
            LEGACY_FORMAT_VERSION => {
                if self.provenance.is_some() || self.has_tables() {
                    return Err(Fault::new(
                        InputErrorKind::Contradiction,
                        "format_version",
                        format!("format 1 holds no calibration tables; write format_version = {CALIBRATION_FORMAT_VERSION} with [provenance]"),
                    ));
                }
            }
            v => {
                return Err(Fault::invalid(
                    "format_version",
                    format!("calibration format version {v} is not supported (this build reads {LEGACY_FORMAT_VERSION} and {CALIBRATION_FORMAT_VERSION})"),
                ))
            }
        }
        if self.rig.trim().is_empty() {
            return Err(Fault::invalid("rig", "name the rig this calibration is for"));
        }
        fn check<T>(t: &Option<T>, key: &str, f: impl Fn(&T) -> Result<(), Fault>) -> Result<(), Fault> {
            t.as_ref().map_or(Ok(()), |t| f(t).map_err(|e| e.under(key)))
        }
        check(&self.projector_response, "projector_response", ProjectorResponse::validate)?;
        check(&self.screen, "screen", ScreenGeometry::validate)?;
        check(&self.screen_flat_field, "screen_flat_field", FlatField::validate)?;
        check(&self.region_scales, "region_scales", RegionScales::validate)?;
        check(&self.pan_tilt, "pan_tilt", PanTiltKinematics::validate)?;
        check(&self.mesh_registration, "mesh_registration", MeshRegistration::validate)?;
        if let (Some(s), Some(g)) = (&self.screen, &self.screen_flat_field) {
            if (s.projector_width_px, s.projector_height_px) != (g.map.width_px, g.map.height_px) {
                return Err(Fault::new(InputErrorKind::Contradiction, "width_px", "screen flat field is not at the projector's resolution").under("map").under("screen_flat_field"));
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, cam) in self.cameras.iter().enumerate() {
            cam.validate().map_err(|f| f.at_index(i).under("cameras"))?;
            if !names.insert(cam.name.as_str()) {
                return Err(Fault::new(InputErrorKind::Duplicate, "name", format!("camera `{}` appears twice", cam.name)).at_index(i).under("cameras"));
            }
        }
        Ok(())
    }

    pub(crate) fn sidecars_mut(&mut self) -> Vec<SidecarSlot<'_>> {
        let mut out = Vec::new();
        if let Some(s) = &mut self.screen {
            if let Some(m) = &mut s.dense_map {
                out.push(SidecarSlot { role: "screen-dense_map".into(), field: vec![key("screen"), key("dense_map")], channels: SCREEN_MAP_CHANNELS, map: m });
            }
        }
        if let Some(g) = &mut self.screen_flat_field {
            out.push(SidecarSlot { role: "screen_flat_field".into(), field: vec![key("screen_flat_field"), key("map")], channels: FLAT_FIELD_CHANNELS, map: &mut g.map });
        }
        for (i, cam) in self.cameras.iter_mut().enumerate() {
            let at = |table: &str| vec![key("cameras"), Segment::Index(i), key(table), key("map")];
            if let Some(f) = &mut cam.flat_field {
                out.push(SidecarSlot { role: format!("{}-flat_field", cam.name), field: at("flat_field"), channels: FLAT_FIELD_CHANNELS, map: &mut f.map });
            }
            if let Some(m) = cam.black_level.as_mut().and_then(|b| b.map.as_mut()) {
                out.push(SidecarSlot { role: format!("{}-black_level", cam.name), field: at("black_level"), channels: BLACK_LEVEL_CHANNELS, map: m });
            }
        }
        out
    }

    // ---- what consumers need: each names the missing table and the file ----

    fn missing(&self, table: &str) -> CalibrationError {
        let file = if self.source.file.is_empty() { "<calibration in memory>".to_string() } else { self.source.file.clone() };
        CalibrationError::MissingTable {
            file,
            table: table.to_string(),
            hint: "this calibration is partial; run that calibration step or use a set that has it".into(),
        }
    }

    pub fn require_provenance(&self) -> Result<&Provenance, CalibrationError> {
        self.provenance.as_ref().ok_or_else(|| self.missing("provenance"))
    }
    pub fn require_projector_response(&self) -> Result<&ProjectorResponse, CalibrationError> {
        self.projector_response.as_ref().ok_or_else(|| self.missing("projector_response"))
    }
    pub fn require_screen(&self) -> Result<&ScreenGeometry, CalibrationError> {
        self.screen.as_ref().ok_or_else(|| self.missing("screen"))
    }
    pub fn require_screen_flat_field(&self) -> Result<&FlatField, CalibrationError> {
        self.screen_flat_field.as_ref().ok_or_else(|| self.missing("screen_flat_field"))
    }
    pub fn require_region_scales(&self) -> Result<&RegionScales, CalibrationError> {
        self.region_scales.as_ref().ok_or_else(|| self.missing("region_scales"))
    }
    pub fn require_pan_tilt(&self) -> Result<&PanTiltKinematics, CalibrationError> {
        self.pan_tilt.as_ref().ok_or_else(|| self.missing("pan_tilt"))
    }
    pub fn require_mesh_registration(&self) -> Result<&MeshRegistration, CalibrationError> {
        self.mesh_registration.as_ref().ok_or_else(|| self.missing("mesh_registration"))
    }

    pub fn camera(&self, name: &str) -> Option<&CameraCalibration> {
        self.cameras.iter().find(|c| c.name == name)
    }
    pub fn require_camera(&self, name: &str) -> Result<&CameraCalibration, CalibrationError> {
        self.camera(name).ok_or_else(|| self.missing(&format!("cameras (name = \"{name}\")")))
    }

    fn require_in_camera<'a, T>(&'a self, camera: &str, table: &str, get: impl Fn(&'a CameraCalibration) -> Option<&'a T>) -> Result<&'a T, CalibrationError> {
        let cam = self.require_camera(camera)?;
        get(cam).ok_or_else(|| self.missing(&format!("cameras (name = \"{camera}\").{table}")))
    }
    pub fn require_intrinsics(&self, camera: &str) -> Result<&CameraIntrinsics, CalibrationError> {
        self.require_in_camera(camera, "intrinsics", |c| c.intrinsics.as_ref())
    }
    pub fn require_camera_response(&self, camera: &str) -> Result<&CameraResponse, CalibrationError> {
        self.require_in_camera(camera, "response", |c| c.response.as_ref())
    }
    pub fn require_dark(&self, camera: &str) -> Result<&DarkModel, CalibrationError> {
        self.require_in_camera(camera, "dark", |c| c.dark.as_ref())
    }
    pub fn require_photon_transfer(&self, camera: &str) -> Result<&PhotonTransfer, CalibrationError> {
        self.require_in_camera(camera, "photon_transfer", |c| c.photon_transfer.as_ref())
    }
    pub fn require_camera_flat_field(&self, camera: &str) -> Result<&FlatField, CalibrationError> {
        self.require_in_camera(camera, "flat_field", |c| c.flat_field.as_ref())
    }
    pub fn require_mixing(&self, camera: &str) -> Result<&Mixing, CalibrationError> {
        self.require_in_camera(camera, "mixing", |c| c.mixing.as_ref())
    }
    pub fn require_black_level(&self, camera: &str) -> Result<&BlackLevel, CalibrationError> {
        self.require_in_camera(camera, "black_level", |c| c.black_level.as_ref())
    }
    pub fn require_colour(&self, camera: &str) -> Result<&ColourTransform, CalibrationError> {
        self.require_in_camera(camera, "colour", |c| c.colour.as_ref())
    }
}
