//! Strict TOML parsing for calibration files. `parse_toml` does the work; this adds the
//! units calibration uses that the rig's list does not know (`_electrons`, `_rel`, …),
//! so `read_noise` for `read_noise_electrons` is a unit fault that names the key to use,
//! not a bare unknown key.

use crate::input_error::{parse_toml, InputError, InputErrorKind};
use serde::de::DeserializeOwned;

/// Unit words of calibration keys. A key is its stem plus one of these.
const CALIBRATION_UNITS: &[&str] = &[
    "_electrons_per_count", "_electrons", "_counts_per_sec", "_counts", "_secs", "_px", "_m", "_rad", "_deg",
    "_rel", "_mm", "_ms",
];

pub fn parse_strict<T: DeserializeOwned>(text: &str, file: &str) -> Result<T, InputError> {
    parse_toml(text, file).map_err(reclassify_unit)
}

fn stem(key: &str) -> &str {
    CALIBRATION_UNITS.iter().find_map(|u| key.strip_suffix(u)).unwrap_or(key)
}

/// An unknown key whose stem matches an expected key's stem is a unit fault.
fn reclassify_unit(e: InputError) -> InputError {
    if e.kind != InputErrorKind::UnknownKey {
        return e;
    }
    let Some(unknown) = e.field.clone() else { return e };
    // `parse_toml` lists the expected keys after "expected one of ", comma-separated.
    let expected: Vec<&str> = e.reason.split("expected one of ").nth(1).map(|s| s.split(", ").collect()).unwrap_or_default();
    let s = stem(&unknown);
    let Some(with_unit) = expected.iter().find(|k| **k != unknown && stem(k) == s && **k != s) else { return e };
    let reason = if s == unknown {
        format!("`{unknown}` has no unit; write `{with_unit}`")
    } else {
        format!("`{unknown}` has the wrong unit; write `{with_unit}`")
    };
    InputError { kind: InputErrorKind::Unit, reason, ..e }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Demo {
        read_noise_electrons: f64,
        gain_rel: f64,
    }

    #[test]
    fn a_calibration_unit_missing_is_a_unit_fault_with_the_line() {
        let e = parse_strict::<Demo>("gain_rel = 1.0\nread_noise = 2.0\n", "c.toml").unwrap_err();
        assert_eq!(e.kind, InputErrorKind::Unit, "{e}");
        assert_eq!(e.location.map(|l| l.line), Some(2));
        assert!(e.reason.contains("read_noise_electrons"), "{e}");
    }

    #[test]
    fn an_unrelated_unknown_key_stays_unknown() {
        let e = parse_strict::<Demo>("gain_rel = 1.0\nread_noise_electrons = 2.0\ncolour = 1\n", "c.toml").unwrap_err();
        assert_eq!(e.kind, InputErrorKind::UnknownKey, "{e}");
        assert_eq!(e.field.as_deref(), Some("colour"));
    }
}
