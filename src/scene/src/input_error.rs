//! One error type for every input file a person writes (rig files, sequences):
//! a single line naming the file and, where the fault has a place, line, column and
//! field. Categories are documented in docs/input-errors.md, each with its exit code.

use serde::de::DeserializeOwned;
use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: usize,
    pub column: usize,
}

/// The category of an input fault; the binary maps each to an exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputErrorKind {
    Syntax,
    UnknownKey,
    WrongType,
    MissingKey,
    Unit,
    Limit,
    Contradiction,
    MissingFile,
    HashMismatch,
    EmptyPlan,
    Duplicate,
    DiskTooSmall,
    /// Not malformed input but an unreadable file (permissions, I/O).
    Io,
    /// A value that is wrong on its own (negative duration, NaN, bad name).
    InvalidValue,
}

impl InputErrorKind {
    pub fn name(self) -> &'static str {
        match self {
            InputErrorKind::Syntax => "syntax",
            InputErrorKind::UnknownKey => "unknown-key",
            InputErrorKind::WrongType => "wrong-type",
            InputErrorKind::MissingKey => "missing-key",
            InputErrorKind::Unit => "unit",
            InputErrorKind::Limit => "limit",
            InputErrorKind::Contradiction => "contradiction",
            InputErrorKind::MissingFile => "missing-file",
            InputErrorKind::HashMismatch => "hash-mismatch",
            InputErrorKind::EmptyPlan => "empty-plan",
            InputErrorKind::Duplicate => "duplicate",
            InputErrorKind::DiskTooSmall => "disk-too-small",
            InputErrorKind::Io => "io",
            InputErrorKind::InvalidValue => "invalid-value",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct InputError {
    pub kind: InputErrorKind,
    pub file: String,
    pub location: Option<Location>,
    pub field: Option<String>,
    pub reason: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(loc) = self.location {
            write!(f, ":{}:{}", loc.line, loc.column)?;
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        // One line, always: a reason that spans lines (toml's) is folded.
        let reason = self.reason.split_whitespace().collect::<Vec<_>>().join(" ");
        write!(f, ": {reason} [{}]", self.kind.name())
    }
}

impl InputError {
    pub fn new(kind: InputErrorKind, file: impl Into<String>, reason: impl Into<String>) -> Self {
        InputError { kind, file: file.into(), location: None, field: None, reason: reason.into() }
    }
    pub fn at(mut self, location: Option<Location>) -> Self {
        self.location = location;
        self
    }
    pub fn field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, byte_offset: usize) -> Location {
    let offset = byte_offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    Location { line, column: before[line_start..].chars().count() + 1 }
}

/// Where `key = …` first appears on a line of its own under `[table]` (or at the top
/// when `table` is empty). Good enough for the flat files we write; a key not found
/// gives `None` and the error still names the field.
pub fn find_key(text: &str, table: &str, key: &str, occurrence: usize) -> Option<Location> {
    let mut current = String::new();
    let mut seen = 0usize;
    let mut offset = 0usize;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix('[') {
            let name = rest.trim_start_matches('[').split(']').next().unwrap_or("").trim();
            current = name.to_string();
        } else if current == table {
            let k = trimmed.split('=').next().unwrap_or("").trim();
            if k == key && trimmed.contains('=') {
                if seen == occurrence {
                    let indent = line.len() - trimmed.len();
                    return Some(line_col(text, offset + indent));
                }
                seen += 1;
            }
        }
        offset += line.len();
    }
    None
}

/// Parse TOML strictly into `T`, turning the parser's and serde's complaints into an
/// [`InputError`] with line, column and the key at fault. An unknown key that is a
/// known key with its unit missing or changed (`exposure` or `exposure_ms` for
/// `exposure_secs`) is reported as a unit fault, naming the key to use.
pub fn parse_toml<T: DeserializeOwned>(text: &str, file: &str) -> Result<T, InputError> {
    toml::from_str::<T>(text).map_err(|e| classify_toml_error(&e, text, file))
}

fn classify_toml_error(e: &toml::de::Error, text: &str, file: &str) -> InputError {
    let message = e.message().trim().to_string();
    let location = e.span().map(|s| line_col(text, s.start));
    let key_at_span = e.span().map(|s| {
        text[s.start.min(text.len())..s.end.min(text.len())]
            .trim_matches(|c: char| c == '"' || c == '\'' || c.is_whitespace())
            .to_string()
    });
    let between = |s: &str, a: &str, b: char| -> Option<String> {
        let i = s.find(a)? + a.len();
        let rest = &s[i..];
        Some(rest[..rest.find(b)?].to_string())
    };
    if let Some(unknown) = between(&message, "unknown field `", '`') {
        let expected: Vec<String> = message
            .split("expected ")
            .nth(1)
            .map(|s| s.split('`').skip(1).step_by(2).map(str::to_string).collect())
            .unwrap_or_default();
        if let Some(with_unit) = unit_variant(&unknown, &expected) {
            let reason = if stem(&unknown) == unknown {
                format!("`{unknown}` has no unit; write `{with_unit}`")
            } else {
                format!("`{unknown}` has the wrong unit; write `{with_unit}`")
            };
            return InputError::new(InputErrorKind::Unit, file, reason).at(location).field(unknown);
        }
        let reason = if expected.is_empty() {
            format!("unknown key `{unknown}`")
        } else {
            format!("unknown key `{unknown}`; expected one of {}", expected.join(", "))
        };
        return InputError::new(InputErrorKind::UnknownKey, file, reason).at(location).field(unknown);
    }
    if let Some(missing) = between(&message, "missing field `", '`') {
        return InputError::new(InputErrorKind::MissingKey, file, format!("missing required key `{missing}`"))
            .at(location)
            .field(missing);
    }
    if message.starts_with("invalid type") || message.starts_with("invalid value") {
        let mut err = InputError::new(InputErrorKind::WrongType, file, message).at(location);
        if let Some(k) = key_at_span.filter(|k| is_bare_key(k)) {
            err = err.field(k);
        }
        return err;
    }
    if message.starts_with("duplicate key") {
        return InputError::new(InputErrorKind::Duplicate, file, message).at(location);
    }
    // Anything else is the parser's: syntax.
    let kind = InputErrorKind::Syntax;
    InputError::new(kind, file, format!("TOML: {message}")).at(location)
}

/// Unit words of every input file's keys (rig, sequence, calibration). A key is its stem
/// plus one of these; an unknown key with a known key's stem is a unit fault.
const UNIT_SUFFIXES: &[&str] = &[
    "_secs", "_ms", "_us", "_ns", "_s", "_sec", "_seconds", "_min", "_hours", "_deg", "_rad", "_deg_per_sec",
    "_rad_per_sec", "_deg_per_sec2", "_rad_per_sec2", "_db", "_m", "_mm", "_cm", "_bytes", "_mb", "_gb",
    "_counts", "_hz", "_px", "_electrons", "_electrons_per_count", "_counts_per_sec", "_rel", "_fraction",
    "_fraction_per_hour",
];

fn stem(key: &str) -> &str {
    let mut best = key;
    for suffix in UNIT_SUFFIXES {
        if let Some(s) = key.strip_suffix(suffix) {
            if s.len() < best.len() {
                best = s;
            }
        }
    }
    best
}

fn unit_variant(unknown: &str, expected: &[String]) -> Option<String> {
    let s = stem(unknown);
    expected.iter().find(|k| k.as_str() != unknown && k.as_str() != s && stem(k) == s).cloned()
}

fn is_bare_key(k: &str) -> bool {
    !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Demo {
        exposure_secs: f64,
        name: String,
    }

    #[test]
    fn a_unitless_key_is_a_unit_fault_naming_the_key_to_use() {
        let e = parse_toml::<Demo>("name = \"a\"\nexposure = 0.1\n", "x.toml").unwrap_err();
        assert_eq!(e.kind, InputErrorKind::Unit);
        assert_eq!(e.location, Some(Location { line: 2, column: 1 }));
        assert_eq!(e.to_string(), "x.toml:2:1: exposure: `exposure` has no unit; write `exposure_secs` [unit]");
    }

    #[test]
    fn a_wrong_unit_is_named_as_such() {
        let e = parse_toml::<Demo>("name = \"a\"\nexposure_ms = 10\n", "x.toml").unwrap_err();
        assert_eq!(e.kind, InputErrorKind::Unit);
        assert!(e.reason.contains("wrong unit"), "{e}");
    }

    #[test]
    fn missing_and_unknown_and_wrong_type_are_told_apart() {
        assert_eq!(parse_toml::<Demo>("name = \"a\"\n", "x").unwrap_err().kind, InputErrorKind::MissingKey);
        assert_eq!(
            parse_toml::<Demo>("name = \"a\"\nexposure_secs = 1.0\ncolour = 1\n", "x").unwrap_err().kind,
            InputErrorKind::UnknownKey
        );
        let e = parse_toml::<Demo>("name = 3\nexposure_secs = 1.0\n", "x").unwrap_err();
        assert_eq!(e.kind, InputErrorKind::WrongType);
        assert_eq!(e.location.map(|l| l.line), Some(1));
    }

    #[test]
    fn syntax_errors_carry_line_and_column() {
        let e = parse_toml::<Demo>("name = \"a\"\nexposure_secs = = 1\n", "x").unwrap_err();
        assert_eq!(e.kind, InputErrorKind::Syntax);
        assert_eq!(e.location.map(|l| l.line), Some(2));
    }

    #[test]
    fn find_key_looks_inside_the_named_table() {
        let text = "a = 1\n[t]\na = 2\n[[u]]\na = 3\n[[u]]\na = 4\n";
        assert_eq!(find_key(text, "t", "a", 0), Some(Location { line: 3, column: 1 }));
        assert_eq!(find_key(text, "u", "a", 1), Some(Location { line: 7, column: 1 }));
        assert_eq!(find_key(text, "", "a", 0), Some(Location { line: 1, column: 1 }));
    }
}
