//! The rig file: one schema for a real rig and for the simulated one. Which devices,
//! on which ports or addresses, with which declared limits and capabilities, where the
//! cameras stand, and the calibration it uses (by content hash). The physical
//! parameters of the simulated rig beyond the plain simulators' belong to the twin.
//!
//! Angles are degrees in the file (the interface) and radians once loaded.

use crate::hash::ContentHash;
use crate::input_error::{find_key, parse_toml, InputError, InputErrorKind};
use crate::sync::{check_sync, SyncSpec};
use crate::world::{check_values, World, WorldSpec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub const RIG_FORMAT_VERSION: u32 = 1;

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    pub format_version: u32,
    pub name: String,
    /// The calibration file this rig uses, relative to the rig file's folder.
    pub calibration_file: String,
    /// The calibration's content hash (`sha256:<hex>`); a mismatch refuses every plan.
    pub calibration_sha256: String,
    pub pan_tilt: PanTiltSpec,
    pub projector: ProjectorSpec,
    pub cameras: Vec<CameraSpec>,
    #[serde(default)]
    pub simulation: Option<SimulationSpec>,
    #[serde(default)]
    pub suspenders: Option<SuspendersSpec>,
    /// The physical rig the digital twin renders (world/mod.rs); absent on real rigs.
    /// Not serialised when absent, so a rig without it writes out as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<WorldSpec>,
    /// Where the frame code is shown and seen (sync.rs); absent: frames are not checked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sync: Option<SyncSpec>,
}

/// Conditions that suspend a capture until they clear (besides a lost link or a
/// pan/tilt fault, which always do).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspendersSpec {
    /// Before each pose, every camera takes a frame of the blanked screen; a mean rate
    /// above this (room light: a door opened, a lamp on) suspends the capture.
    pub ambient_max_counts_per_sec: f64,
    /// Exposure of that check frame.
    pub ambient_check_exposure_secs: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PanTiltDriver {
    /// The plain simulator: commands mirrored to states with timing.
    Sim,
    FlirPtu,
    Dynamixel,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TorqueAfterRun {
    /// Keep the axes powered (the object stays where it is).
    Hold,
    /// Release the motors (safe to touch; the pose may sag).
    Release,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanTiltSpec {
    pub driver: PanTiltDriver,
    /// Stable serial port name (`/dev/serial/by-id/…`) for serial drivers.
    #[serde(default)]
    pub port: Option<String>,
    #[serde(default)]
    pub baud: Option<u32>,
    /// Servo IDs on a Dynamixel bus (default 1 and 2).
    #[serde(default)]
    pub pan_id: Option<u8>,
    #[serde(default)]
    pub tilt_id: Option<u8>,
    pub pan_min_deg: f64,
    pub pan_max_deg: f64,
    pub tilt_min_deg: f64,
    pub tilt_max_deg: f64,
    pub max_speed_deg_per_sec: f64,
    pub max_accel_deg_per_sec2: f64,
    /// Every pose is approached from this far below, in both axes, so backlash is
    /// always taken up in the same direction.
    pub backlash_approach_deg: f64,
    pub torque_after_run: TorqueAfterRun,
    /// Where a clean stop parks the unit; absent: it stays where it is.
    #[serde(default)]
    pub park_pan_deg: Option<f64>,
    #[serde(default)]
    pub park_tilt_deg: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProjectorDriver {
    Sim,
    Headless,
    Window,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectorSpec {
    pub driver: ProjectorDriver,
    pub width_px: u32,
    pub height_px: u32,
    pub refresh_hz: f64,
    /// Refresh periods from submission to light on the screen.
    pub latency_frames: u32,
    /// How long the projector shows white before the first pose of a run, so its lamp
    /// is warm (0: no warm-up). The plan starts its poses this much later.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub warmup_secs: f64,
    #[serde(default)]
    pub monitor: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CameraDriver {
    Sim,
    Aravis,
    V4l,
    Still,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub name: String,
    pub driver: CameraDriver,
    /// Device address: IP or GenICam id, `/dev/video…`, or a folder for still cameras.
    #[serde(default)]
    pub address: Option<String>,
    pub width_px: u32,
    pub height_px: u32,
    pub bit_depth: u32,
    pub pedestal_counts: f64,
    pub exposure_min_secs: f64,
    pub exposure_max_secs: f64,
    pub gain_min_db: f64,
    pub gain_max_db: f64,
    pub pixel_formats: Vec<String>,
    /// Sensor readout and transfer after the exposure ends.
    pub readout_secs: f64,
    /// Camera centre in the rig frame.
    pub position_m: [f64; 3],
    /// Optical axis (z forward) in the rig frame; need not be normalised.
    pub forward: [f64; 3],
}

/// Parameters of the plain simulators (noise in electrons, as in image-formation.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    pub electrons_per_count: f64,
    pub read_noise_electrons: f64,
    pub full_well_electrons: f64,
    pub dark_current_electrons_per_sec: f64,
    /// Photo-electrons per second per pixel from a fully lit white screen.
    pub white_signal_electrons_per_sec: f64,
}

/// A rig file as loaded: its content, where it came from and its hash.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedRig {
    pub rig: RigFile,
    pub source: String,
    pub folder: Option<PathBuf>,
    pub rig_sha256: ContentHash,
    /// The file's text, as hashed: a run keeps a copy.
    pub text: String,
    /// `[world]` resolved: the object's mesh loaded and the geometry checked.
    pub world: Option<World>,
}

impl RigFile {
    /// Parse and check a rig file's text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<RigFile, InputError> {
        let rig: RigFile = parse_toml(text, source)?;
        rig.validate(text, source)?;
        Ok(rig)
    }

    fn validate(&self, text: &str, source: &str) -> Result<(), InputError> {
        let fault = |kind, table: &str, key: &str, reason: String| {
            InputError::new(kind, source, reason).at(find_key(text, table, key, 0)).field(if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            })
        };
        if self.format_version != RIG_FORMAT_VERSION {
            return Err(fault(
                InputErrorKind::InvalidValue,
                "",
                "format_version",
                format!("rig format version {} is not supported (this build reads {RIG_FORMAT_VERSION})", self.format_version),
            ));
        }
        let pt = &self.pan_tilt;
        for (key, lo, hi) in [
            ("pan_min_deg", pt.pan_min_deg, pt.pan_max_deg),
            ("tilt_min_deg", pt.tilt_min_deg, pt.tilt_max_deg),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(fault(InputErrorKind::Contradiction, "pan_tilt", key, format!("minimum {lo} is not below maximum {hi}")));
            }
        }
        for (key, v) in [
            ("max_speed_deg_per_sec", pt.max_speed_deg_per_sec),
            ("max_accel_deg_per_sec2", pt.max_accel_deg_per_sec2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(fault(InputErrorKind::InvalidValue, "pan_tilt", key, format!("{v} must be positive")));
            }
        }
        if !(pt.backlash_approach_deg.is_finite() && pt.backlash_approach_deg >= 0.0) {
            return Err(fault(InputErrorKind::InvalidValue, "pan_tilt", "backlash_approach_deg", "must be zero or positive".into()));
        }
        if matches!(pt.driver, PanTiltDriver::FlirPtu | PanTiltDriver::Dynamixel) && pt.port.is_none() {
            return Err(fault(InputErrorKind::MissingKey, "pan_tilt", "driver", "a serial pan/tilt needs `port`".into()));
        }
        if pt.park_pan_deg.is_some() != pt.park_tilt_deg.is_some() {
            return Err(fault(InputErrorKind::Contradiction, "pan_tilt", "park_pan_deg", "give both park_pan_deg and park_tilt_deg, or neither".into()));
        }
        let pr = &self.projector;
        if pr.width_px == 0 || pr.height_px == 0 || pr.refresh_hz.is_nan() || pr.refresh_hz <= 0.0 {
            return Err(fault(InputErrorKind::InvalidValue, "projector", "width_px", "resolution and refresh must be positive".into()));
        }
        if !(pr.warmup_secs.is_finite() && pr.warmup_secs >= 0.0) {
            return Err(fault(InputErrorKind::InvalidValue, "projector", "warmup_secs", format!("{} s must be zero or positive", pr.warmup_secs)));
        }
        if self.cameras.is_empty() {
            return Err(InputError::new(InputErrorKind::MissingKey, source, "a rig needs at least one [[cameras]] entry").field("cameras"));
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, cam) in self.cameras.iter().enumerate() {
            let at = |key: &str, kind, reason: String| {
                InputError::new(kind, source, reason).at(find_key(text, "cameras", key, i)).field(format!("cameras[{i}].{key}"))
            };
            if !names.insert(cam.name.as_str()) {
                return Err(at("name", InputErrorKind::Duplicate, format!("camera name `{}` is used twice", cam.name)));
            }
            if !(cam.exposure_min_secs > 0.0 && cam.exposure_min_secs <= cam.exposure_max_secs) {
                return Err(at("exposure_min_secs", InputErrorKind::Contradiction, "exposure range is empty or not positive".into()));
            }
            if cam.gain_min_db > cam.gain_max_db {
                return Err(at("gain_min_db", InputErrorKind::Contradiction, "gain range is empty".into()));
            }
            if !(1..=16).contains(&cam.bit_depth) {
                return Err(at("bit_depth", InputErrorKind::InvalidValue, format!("{} bits is not 1..=16", cam.bit_depth)));
            }
            if cam.width_px == 0 || cam.height_px == 0 {
                return Err(at("width_px", InputErrorKind::InvalidValue, "sensor size must be positive".into()));
            }
            if cam.pixel_formats.is_empty() {
                return Err(at("pixel_formats", InputErrorKind::MissingKey, "at least one pixel format".into()));
            }
        }
        if let Some(world) = &self.world {
            check_values(world, self, text, source)?;
        }
        if let Some(sync) = &self.sync {
            check_sync(sync, self, text, source)?;
        }
        Ok(())
    }

    pub fn camera(&self, name: &str) -> Option<&CameraSpec> {
        self.cameras.iter().find(|c| c.name == name)
    }
}

impl LoadedRig {
    /// Load a rig file and check that its calibration file hashes as it says.
    pub fn load(path: &Path) -> Result<LoadedRig, InputError> {
        let source = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| {
            let kind = if e.kind() == std::io::ErrorKind::NotFound { InputErrorKind::MissingFile } else { InputErrorKind::Io };
            InputError::new(kind, &source, format!("cannot read rig file: {e}"))
        })?;
        let text = String::from_utf8(bytes.clone())
            .map_err(|_| InputError::new(InputErrorKind::Syntax, &source, "rig file is not UTF-8"))?;
        let rig = RigFile::parse(&text, &source)?;
        let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut loaded =
            LoadedRig { rig, source, folder: Some(folder), rig_sha256: ContentHash::of(&bytes), text: text.clone(), world: None };
        loaded.check_calibration(&text)?;
        loaded.resolve_world()?;
        Ok(loaded)
    }

    /// A rig embedded in the binary, with its calibration given as bytes.
    pub fn from_embedded(name: &str, text: &str, calibration: &[u8]) -> Result<LoadedRig, InputError> {
        let rig = RigFile::parse(text, name)?;
        let mut loaded = LoadedRig {
            rig,
            source: name.to_string(),
            folder: None,
            rig_sha256: ContentHash::of(text.as_bytes()),
            text: text.to_string(),
            world: None,
        };
        loaded.compare_calibration(text, &ContentHash::of(calibration))?;
        loaded.resolve_world()?;
        Ok(loaded)
    }

    /// Load the world's object and check its geometry (after the values, which
    /// `RigFile::parse` checked).
    fn resolve_world(&mut self) -> Result<(), InputError> {
        if let Some(spec) = &self.rig.world {
            self.world = Some(World::resolve(spec, &self.rig, self.folder.as_deref(), &self.text, &self.source)?);
        }
        Ok(())
    }

    pub fn calibration_path(&self) -> Option<PathBuf> {
        self.folder.as_ref().map(|f| f.join(&self.rig.calibration_file))
    }

    fn check_calibration(&self, text: &str) -> Result<(), InputError> {
        let Some(path) = self.calibration_path() else { return Ok(()) };
        let bytes = std::fs::read(&path).map_err(|e| {
            InputError::new(InputErrorKind::MissingFile, &self.source, format!("calibration file {}: {e}", path.display()))
                .at(find_key(text, "", "calibration_file", 0))
                .field("calibration_file")
        })?;
        self.compare_calibration(text, &ContentHash::of(&bytes))
    }

    fn compare_calibration(&self, text: &str, actual: &ContentHash) -> Result<(), InputError> {
        if actual.0 != self.rig.calibration_sha256 {
            return Err(InputError::new(
                InputErrorKind::HashMismatch,
                &self.source,
                format!("names calibration {} but {} hashes to {actual}", self.rig.calibration_sha256, self.rig.calibration_file),
            )
            .at(find_key(text, "", "calibration_sha256", 0))
            .field("calibration_sha256"));
        }
        Ok(())
    }

    /// The calibration this rig names, loaded (sidecars and their hashes checked) and
    /// checked against the rig (its name, cameras, image sizes, the projector's
    /// resolution). `None` for a rig embedded in the binary, whose calibration is
    /// compiled in with it (its hash checked when it was loaded).
    pub fn load_calibration(&self) -> Result<Option<crate::calibration::CalibrationSet>, crate::calibration::CalibrationError> {
        let Some(path) = self.calibration_path() else { return Ok(None) };
        let set = crate::calibration::CalibrationSet::load(&path)?;
        if let Err(fault) = set.check_matches_rig(&self.rig) {
            let text = std::fs::read_to_string(&path).ok();
            return Err(fault.into_input_error(&path.display().to_string(), text.as_deref()).into());
        }
        Ok(Some(set))
    }

    pub fn calibration_sha256(&self) -> ContentHash {
        ContentHash(self.rig.calibration_sha256.clone())
    }
}
