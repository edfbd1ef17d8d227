//! Exit statuses, documented in docs/exit-codes.md. Partial success never exits 0.

use std::process::ExitCode;
use vilcap::records::ExitStatus;

pub const DONE: u8 = 0;
pub const FAILED: u8 = 1;
pub const INVALID_INPUT: u8 = 2;
pub const STOPPED: u8 = 3;
pub const HALTED: u8 = 4;
pub const PAUSED: u8 = 5;
pub const BROKEN: u8 = 6;
pub const DISK_TOO_SMALL: u8 = 7;
/// The run is not in a state for this command (no live process, already done, busy).
pub const NOT_APPLICABLE: u8 = 8;

pub fn for_status(status: ExitStatus) -> ExitCode {
    ExitCode::from(match status {
        ExitStatus::Done => DONE,
        ExitStatus::Stopped => STOPPED,
        ExitStatus::Halted => HALTED,
        ExitStatus::Paused => PAUSED,
        ExitStatus::Failed => FAILED,
        ExitStatus::Broken => BROKEN,
    })
}

/// The exit code for an error that ended a command.
pub fn for_error(e: &anyhow::Error) -> u8 {
    use vilcap::runner::RunError;
    use vilcap_scene::{InputError, InputErrorKind};
    for cause in e.chain() {
        if let Some(input) = cause.downcast_ref::<InputError>() {
            return if input.kind == InputErrorKind::DiskTooSmall { DISK_TOO_SMALL } else { INVALID_INPUT };
        }
        if let Some(run) = cause.downcast_ref::<RunError>() {
            return match run {
                RunError::Busy { .. } | RunError::Complete { .. } => NOT_APPLICABLE,
                _ => FAILED,
            };
        }
        if cause.downcast_ref::<NotApplicable>().is_some() {
            return NOT_APPLICABLE;
        }
        // A path that is not a run, or a run name that cannot be one: a bad argument.
        if let Some(vilcap::records::RecordsError::NotARun { .. } | vilcap::records::RecordsError::InvalidName { .. }) =
            cause.downcast_ref::<vilcap::records::RecordsError>()
        {
            return INVALID_INPUT;
        }
    }
    FAILED
}

/// A command that does not apply to the run as it is.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NotApplicable(pub String);
