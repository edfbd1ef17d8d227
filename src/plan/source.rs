//! Where a sequence comes from (a file or the embedded demo) and which rig it names.

use super::compile::CompileOptions;
use super::fault::Faults;
use super::parse::parse_sequence;
use crate::embedded::{DEMO_SEQUENCE, DEMO_SEQUENCE_NAME, SIM_CALIBRATION, SIM_RIG, SIM_RIG_NAME};
use std::path::{Path, PathBuf};
use vilcap_scene::{InputError, InputErrorKind, LoadedRig};

/// A sequence's text and provenance, read once so that its hash is of what was parsed.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceSource {
    pub text: String,
    /// A path, or `embedded:…`.
    pub source: String,
    /// The folder `image_file`s resolve against; `None` for the embedded demo.
    pub folder: Option<PathBuf>,
}

impl SequenceSource {
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let source = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| {
            let kind = if e.kind() == std::io::ErrorKind::NotFound { InputErrorKind::MissingFile } else { InputErrorKind::Io };
            InputError::new(kind, &source, format!("cannot read sequence file: {e}"))
        })?;
        let text = String::from_utf8(bytes).map_err(|_| InputError::new(InputErrorKind::Syntax, &source, "sequence file is not UTF-8"))?;
        Ok(SequenceSource { text, source, folder: Some(path.parent().map(Path::to_path_buf).unwrap_or_default()) })
    }

    pub fn embedded_demo() -> Self {
        SequenceSource { text: DEMO_SEQUENCE.to_string(), source: DEMO_SEQUENCE_NAME.to_string(), folder: None }
    }

    pub(crate) fn faults(&self) -> Faults<'_> {
        Faults { text: &self.text, file: &self.source }
    }
}

/// The rig the sequence names: the embedded sim rig for the embedded sequence when the
/// rig is "sim" (a fresh machine has no calibration folder), else
/// `<calibration_root>/<rig>/rig.toml`.
pub fn resolve_rig(seq: &SequenceSource, opts: &CompileOptions) -> Result<LoadedRig, InputError> {
    let file = parse_sequence(&seq.text, &seq.source)?;
    let faults = seq.faults();
    // The name becomes a path component: no separators, no `..`.
    if !is_plain_name(&file.rig) || file.rig.chars().all(|c| c == '.') {
        return Err(faults.top(InputErrorKind::InvalidValue, "rig", format!("rig name `{}` is not of [A-Za-z0-9._-]+", file.rig)));
    }
    if seq.source == DEMO_SEQUENCE_NAME && file.rig == "sim" {
        return LoadedRig::from_embedded(SIM_RIG_NAME, SIM_RIG, SIM_CALIBRATION);
    }
    let path = opts.calibration_root.join(&file.rig).join("rig.toml");
    if !path.exists() {
        let reason = format!("rig `{}`: rig file {} does not exist", file.rig, path.display());
        return Err(faults.top(InputErrorKind::MissingFile, "rig", reason));
    }
    LoadedRig::load(&path)
}

/// `[A-Za-z0-9._-]+`: sequence and rig names end up in paths and run folder names.
pub fn is_plain_name(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'))
}
