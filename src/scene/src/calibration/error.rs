//! Calibration faults. Everything wrong with a file's content (syntax, keys, values,
//! sidecars) is an [`InputError`] so it reports like every other input file: file, line,
//! column, field, reason. Two faults are not about content: a table a consumer needs
//! that a partial calibration lacks, and a save that cannot write.

use crate::input_error::{InputError, InputErrorKind, Location};
use std::fmt;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    #[error(transparent)]
    Input(#[from] InputError),
    /// `require_*` on a partial calibration.
    #[error("{file}: calibration has no `{table}` table; {hint}")]
    MissingTable { file: String, table: String, hint: String },
    #[error("{file}: cannot write: {reason}")]
    Write { file: String, reason: String },
}

impl CalibrationError {
    /// The input error's category, if it is one (tests and exit codes).
    pub fn input_kind(&self) -> Option<InputErrorKind> {
        match self {
            CalibrationError::Input(e) => Some(e.kind),
            _ => None,
        }
    }
}

/// One step of a path to a field: a key, or an index into an array.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    Key(String),
    Index(usize),
}

/// A fault found by a type's own checks, before it knows which file it is in: the path
/// to the field (built up as the fault travels outward) and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    pub kind: InputErrorKind,
    pub path: Vec<Segment>,
    pub reason: String,
}

impl Fault {
    pub fn new(kind: InputErrorKind, key: &str, reason: impl Into<String>) -> Fault {
        Fault { kind, path: vec![Segment::Key(key.to_string())], reason: reason.into() }
    }
    pub fn invalid(key: &str, reason: impl Into<String>) -> Fault {
        Fault::new(InputErrorKind::InvalidValue, key, reason)
    }
    /// The same fault seen from the table that holds `key`.
    pub fn under(mut self, key: &str) -> Fault {
        self.path.insert(0, Segment::Key(key.to_string()));
        self
    }
    pub fn at_index(mut self, index: usize) -> Fault {
        self.path.insert(0, Segment::Index(index));
        self
    }
    /// `cameras[0].intrinsics.fx_px`.
    pub fn field(&self) -> String {
        field_name(&self.path)
    }
    /// As an input error of `file`, located in `text` (the file's TOML) when given.
    pub fn into_input_error(self, file: &str, text: Option<&str>) -> InputError {
        let location: Option<Location> = text.and_then(|t| super::locate::locate(t, &self.path));
        InputError::new(self.kind, file, self.reason.clone()).at(location).field(self.field())
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field(), self.reason)
    }
}

pub fn field_name(path: &[Segment]) -> String {
    let mut out = String::new();
    for seg in path {
        match seg {
            Segment::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
            }
            Segment::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// Shorthand for the checks: a finite number, a positive one.
pub fn finite(key: &str, v: f64) -> Result<(), Fault> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Fault::invalid(key, format!("{v} is not a finite number")))
    }
}

pub fn positive(key: &str, v: f64) -> Result<(), Fault> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Fault::invalid(key, format!("{v} must be a positive finite number")))
    }
}

pub fn all_finite(key: &str, values: &[f64]) -> Result<(), Fault> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Fault::invalid(key, format!("element {i} ({}) is not a finite number", values[i]))),
    }
}

/// Each table states its own version so one type can change without the others.
pub fn check_version(found: u32, supported: u32, what: &str) -> Result<(), Fault> {
    if found == supported {
        Ok(())
    } else {
        Err(Fault::invalid(
            "format_version",
            format!("{what} format version {found} is not supported (this build reads {supported})"),
        ))
    }
}
