//! Reading and writing a calibration set. The TOML is written by one serializer from
//! one struct order (maps are sorted), so the same content always gives the same bytes
//! and the same hash; sidecars are written before the TOML that names them, each through
//! a temporary file and a rename so a reader never sees half a file.

use super::error::{CalibrationError, Fault};
use super::parse::parse_strict;
use super::set::{CalibrationSet, SetSource};
use crate::hash::ContentHash;
use crate::input_error::{InputError, InputErrorKind};
use std::path::{Path, PathBuf};

/// What `save` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedCalibration {
    pub toml_path: PathBuf,
    pub sidecar_paths: Vec<PathBuf>,
    /// What the rig file's `calibration_sha256` must say.
    pub content_hash: ContentHash,
    /// The set as written: sidecar paths and hashes filled in.
    pub set: CalibrationSet,
}

/// A set ready to write: sidecar names and hashes filled in, the bytes of every file.
struct Prepared {
    set: CalibrationSet,
    sidecars: Vec<(String, Vec<u8>)>,
    toml: String,
}

impl CalibrationSet {
    /// Parse and check a calibration's TOML without reading sidecars (their maps stay
    /// empty); `source` names the file in errors.
    pub fn parse(text: &str, source: &str) -> Result<CalibrationSet, InputError> {
        let mut set: CalibrationSet = parse_strict(text, source)?;
        set.validate().map_err(|f| f.into_input_error(source, Some(text)))?;
        set.source = SetSource { file: source.to_string(), file_sha256: Some(ContentHash::of(text.as_bytes())) };
        Ok(set)
    }

    /// Load a calibration file and its sidecars, checking each sidecar's hash.
    pub fn load(path: &Path) -> Result<CalibrationSet, CalibrationError> {
        let source = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| {
            let kind = if e.kind() == std::io::ErrorKind::NotFound { InputErrorKind::MissingFile } else { InputErrorKind::Io };
            InputError::new(kind, &source, format!("cannot read calibration file: {e}"))
        })?;
        let text = String::from_utf8(bytes).map_err(|_| InputError::new(InputErrorKind::Syntax, &source, "calibration file is not UTF-8"))?;
        let mut set = CalibrationSet::parse(&text, &source)?;
        let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
        for slot in set.sidecars_mut() {
            slot.map.load_image(&folder, slot.channels, &slot.field, &source, &text)?;
        }
        // Again, now that the maps' contents are here to check.
        set.validate().map_err(|f| f.into_input_error(&source, Some(&text)))?;
        Ok(set)
    }

    fn prepare(&self) -> Result<Prepared, CalibrationError> {
        let mut set = self.clone();
        let label = if self.source.file.is_empty() { "<calibration in memory>".to_string() } else { self.source.file.clone() };
        set.validate().map_err(|f| f.into_input_error(&label, None))?;
        let mut sidecars = Vec::new();
        for slot in set.sidecars_mut() {
            if slot.map.image.channels.is_empty() {
                let f = Fault { kind: InputErrorKind::MissingKey, path: slot.field.clone(), reason: "map has no data to write (load it or build it first)".into() };
                return Err(f.into_input_error(&label, None).into());
            }
            let bytes = slot.map.encode().map_err(|reason| CalibrationError::Write { file: slot.role.clone(), reason })?;
            let hash = ContentHash::of(&bytes);
            let hex = hash.0.trim_start_matches("sha256:");
            slot.map.path = format!("{}-{}.exr", slot.role, &hex[..16]);
            slot.map.sha256 = hash.0.clone();
            sidecars.push((slot.map.path.clone(), bytes));
        }
        let toml = toml::to_string(&set).map_err(|e| CalibrationError::Write { file: label, reason: format!("cannot serialise: {e}") })?;
        Ok(Prepared { set, sidecars, toml })
    }

    /// The TOML `save` would write.
    pub fn to_toml(&self) -> Result<String, CalibrationError> {
        Ok(self.prepare()?.toml)
    }

    /// sha256 of the TOML bytes as `save` writes them: what the rig file names.
    pub fn content_hash(&self) -> Result<ContentHash, CalibrationError> {
        Ok(ContentHash::of(self.prepare()?.toml.as_bytes()))
    }

    /// Write `<dir>/<name>.toml` (`.toml` added unless given) and its sidecars in `dir`.
    pub fn save(&self, dir: &Path, name: &str) -> Result<SavedCalibration, CalibrationError> {
        let file_name = if name.ends_with(".toml") { name.to_string() } else { format!("{name}.toml") };
        if file_name.contains(['/', '\\']) || file_name.starts_with('.') {
            return Err(CalibrationError::Write { file: file_name, reason: "the name must be a plain file name".into() });
        }
        let prepared = self.prepare()?;
        let mut sidecar_paths = Vec::new();
        for (rel, bytes) in &prepared.sidecars {
            let path = dir.join(rel);
            write_atomically(&path, bytes)?;
            sidecar_paths.push(path);
        }
        let toml_path = dir.join(&file_name);
        write_atomically(&toml_path, prepared.toml.as_bytes())?;
        let mut set = prepared.set;
        let content_hash = ContentHash::of(prepared.toml.as_bytes());
        set.source = SetSource { file: toml_path.display().to_string(), file_sha256: Some(content_hash.clone()) };
        Ok(SavedCalibration { toml_path, sidecar_paths, content_hash, set })
    }
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CalibrationError> {
    let fail = |e: std::io::Error| CalibrationError::Write { file: path.display().to_string(), reason: e.to_string() };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(fail)
}
