//! The wizard's steps file: which steps, in which order (always the wizard's order),
//! their parameters, the seed of the twin's noise, how many tries a step gets when it
//! runs unattended. Strict: an unknown key or step is an error naming the file, line and
//! key.
//!
//! ```toml
//! format_version = 1
//! seed = 7
//! camera = "cam0"            # the rig's first camera by default
//! steps = ["intrinsics", "dark"]   # every step by default
//! max_attempts = 3           # unattended: a step whose checks fail is redone this often
//! [params.intrinsics]
//! views = 20
//! ```

use super::step::{StepId, ALL_STEPS};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use vilcap_scene::input_error::{find_key, line_col, parse_toml};
use vilcap_scene::{InputError, InputErrorKind};

pub const STEPS_FILE_FORMAT_VERSION: u32 = 1;
pub const DEFAULT_SEED: u64 = 20070;
pub const DEFAULT_MAX_ATTEMPTS: u32 = 3;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStepsFile {
    format_version: u32,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    camera: Option<String>,
    #[serde(default)]
    steps: Option<Vec<String>>,
    #[serde(default)]
    max_attempts: Option<u32>,
    #[serde(default)]
    params: BTreeMap<String, toml::Table>,
}

/// A checked steps file (or the defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct StepsFile {
    pub source: String,
    pub seed: u64,
    pub camera: Option<String>,
    /// In the wizard's order, each once.
    pub steps: Vec<StepId>,
    pub max_attempts: u32,
    pub params: BTreeMap<StepId, toml::Table>,
}

impl Default for StepsFile {
    fn default() -> StepsFile {
        StepsFile { source: "<defaults>".into(), seed: DEFAULT_SEED, camera: None, steps: ALL_STEPS.to_vec(), max_attempts: DEFAULT_MAX_ATTEMPTS, params: BTreeMap::new() }
    }
}

impl StepsFile {
    pub fn load(path: &Path) -> Result<StepsFile, InputError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            let kind = if e.kind() == std::io::ErrorKind::NotFound { InputErrorKind::MissingFile } else { InputErrorKind::Io };
            InputError::new(kind, &source, format!("cannot read the steps file: {e}"))
        })?;
        StepsFile::parse(&text, &source)
    }

    pub fn parse(text: &str, source: &str) -> Result<StepsFile, InputError> {
        let raw: RawStepsFile = parse_toml(text, source)?;
        let fault = |kind, table: &str, key: &str, reason: String| {
            let field = if table.is_empty() { key.to_string() } else { format!("{table}.{key}") };
            InputError::new(kind, source, reason).at(find_key(text, table, key, 0)).field(field)
        };
        if raw.format_version != STEPS_FILE_FORMAT_VERSION {
            return Err(fault(InputErrorKind::InvalidValue, "", "format_version", format!("steps file format {} is not supported (this build reads {STEPS_FILE_FORMAT_VERSION})", raw.format_version)));
        }
        let known = || ALL_STEPS.iter().map(|s| s.name()).collect::<Vec<_>>().join(", ");
        let steps = match &raw.steps {
            None => ALL_STEPS.to_vec(),
            Some(names) => {
                let mut ids = Vec::new();
                for name in names {
                    let id = StepId::parse(name).ok_or_else(|| fault(InputErrorKind::InvalidValue, "", "steps", format!("no step `{name}` (the steps: {})", known())))?;
                    if ids.contains(&id) {
                        return Err(fault(InputErrorKind::Duplicate, "", "steps", format!("step `{name}` is listed twice")));
                    }
                    ids.push(id);
                }
                if ids.is_empty() {
                    return Err(fault(InputErrorKind::InvalidValue, "", "steps", "no steps: list at least one, or leave `steps` out for all".into()));
                }
                ids.sort();
                ids
            }
        };
        let mut params = BTreeMap::new();
        for (name, table) in raw.params {
            // Located at the table's header, `[params.<name>]`.
            let header = |kind, reason: String| {
                let at = text.find(&format!("[params.{name}]")).map(|offset| line_col(text, offset));
                InputError::new(kind, source, reason).at(at).field(format!("params.{name}"))
            };
            let id = StepId::parse(&name).ok_or_else(|| header(InputErrorKind::InvalidValue, format!("no step `{name}` (the steps: {})", known())))?;
            if !steps.contains(&id) {
                return Err(header(InputErrorKind::Contradiction, format!("parameters for `{name}`, which `steps` does not list")));
            }
            let table_name = format!("params.{name}");
            for (key, value) in &table {
                let kind = if id.params().iter().any(|p| p.key == key) { InputErrorKind::InvalidValue } else { InputErrorKind::UnknownKey };
                id.param_value(key, Some(value)).map_err(|reason| fault(kind, &table_name, key, reason))?;
            }
            params.insert(id, table);
        }
        let max_attempts = raw.max_attempts.unwrap_or(DEFAULT_MAX_ATTEMPTS);
        if max_attempts == 0 {
            return Err(fault(InputErrorKind::InvalidValue, "", "max_attempts", "at least 1".into()));
        }
        Ok(StepsFile { source: source.to_string(), seed: raw.seed.unwrap_or(DEFAULT_SEED), camera: raw.camera, steps, max_attempts, params })
    }

    /// The step's parameters (empty when the file gives none).
    pub fn params_of(&self, id: StepId) -> &toml::Table {
        static EMPTY: std::sync::OnceLock<toml::Table> = std::sync::OnceLock::new();
        self.params.get(&id).unwrap_or_else(|| EMPTY.get_or_init(toml::Table::new))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_take_every_step_in_order() {
        let f = StepsFile::parse("format_version = 1\n", "s.toml").unwrap();
        assert_eq!(f.steps, ALL_STEPS.to_vec());
        assert_eq!((f.seed, f.max_attempts), (DEFAULT_SEED, DEFAULT_MAX_ATTEMPTS));
    }

    #[test]
    fn steps_are_put_in_the_wizards_order_with_their_params() {
        let f = StepsFile::parse("format_version = 1\nseed = 3\nsteps = [\"dark\", \"intrinsics\"]\n[params.intrinsics]\nviews = 12\n", "s.toml").unwrap();
        assert_eq!(f.steps, vec![StepId::Intrinsics, StepId::Dark]);
        assert_eq!(f.params_of(StepId::Intrinsics).get("views").and_then(toml::Value::as_integer), Some(12));
        assert!(f.params_of(StepId::Dark).is_empty());
    }

    #[test]
    fn bad_files_name_the_key_and_line() {
        let cases = [
            ("format_version = 1\nsteps = [\"intrinsic\"]\n", "steps", 2, "no step `intrinsic`"),
            ("format_version = 1\nsteps = [\"dark\", \"dark\"]\n", "steps", 2, "twice"),
            ("format_version = 1\nsteps = [\"dark\"]\n[params.intrinsics]\nviews = 3\n", "params.intrinsics", 3, "does not list"),
            ("format_version = 1\nmax_attempts = 0\n", "max_attempts", 2, "at least 1"),
            ("format_version = 2\n", "format_version", 1, "not supported"),
        ];
        for (text, field, line, reason) in cases {
            let e = StepsFile::parse(text, "s.toml").unwrap_err();
            let shown = e.to_string();
            assert_eq!(e.field.as_deref(), Some(field), "{shown}");
            assert_eq!(e.location.map(|l| l.line), Some(line), "{shown}");
            assert!(shown.contains(reason) && shown.contains("s.toml"), "{shown}");
        }
        for (text, field, reason) in [
            ("format_version = 1\n[params.intrinsics]\nveiws = 3\n", "params.intrinsics.veiws", "it takes `views`"),
            ("format_version = 1\n[params.sphere]\nblocks = 3\n", "params.sphere.blocks", "takes no parameters"),
            ("format_version = 1\n[params.intrinsics]\nviews = -3\n", "params.intrinsics.views", "whole number of at least"),
            ("format_version = 1\n[params.intrinsics]\nviews = \"many\"\n", "params.intrinsics.views", "whole number of at least"),
            // Below the step's least value: refused where the file says it, not when the step runs.
            ("format_version = 1\n[params.kinematics]\nposes = 2\n", "params.kinematics.poses", "at least 6"),
        ] {
            let e = StepsFile::parse(text, "s.toml").unwrap_err();
            assert_eq!((e.field.as_deref(), e.location.map(|l| l.line)), (Some(field), Some(3)), "{e}");
            assert!(e.to_string().contains(reason), "{e}");
        }
        let e = StepsFile::parse("format_version = 1\nsead = 3\n", "s.toml").unwrap_err();
        assert!(e.to_string().contains("sead"), "{e}");
    }
}
