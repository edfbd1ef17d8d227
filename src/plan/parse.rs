//! Text → [`SequenceFile`], with the shared TOML classifier's errors completed: full
//! field names (`segments[0].pan_step_deg`) and an unknown enum word reported as a bad
//! value, not as a syntax fault.

use super::locate::qualify;
use super::sequence::SequenceFile;
use vilcap_scene::input_error::parse_toml;
use vilcap_scene::{InputError, InputErrorKind};

pub fn parse_sequence(text: &str, file: &str) -> Result<SequenceFile, InputError> {
    parse_toml::<SequenceFile>(text, file).map_err(|e| qualify(reclassify(e), text))
}

/// serde reports these through the same channel as the parser; they are about values.
fn reclassify(mut err: InputError) -> InputError {
    if err.kind == InputErrorKind::Syntax {
        if let Some(rest) = err.reason.strip_prefix("TOML: ") {
            if rest.starts_with("unknown variant") {
                err.kind = InputErrorKind::InvalidValue;
                err.reason = rest.to_string();
            } else if rest.starts_with("invalid length") {
                err.kind = InputErrorKind::WrongType;
                err.reason = rest.to_string();
            }
        }
    }
    err
}
