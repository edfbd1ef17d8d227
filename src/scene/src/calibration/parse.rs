//! Strict TOML parsing for calibration files: the one input-file parser, whose unit
//! words include calibration's (`_electrons`, `_counts_per_sec`, `_rel`, …), so
//! `read_noise` for `read_noise_electrons` is a unit fault that names the key to use.

use crate::input_error::{parse_toml, InputError};
use serde::de::DeserializeOwned;

pub fn parse_strict<T: DeserializeOwned>(text: &str, file: &str) -> Result<T, InputError> {
    parse_toml(text, file)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input_error::InputErrorKind;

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
