//! Building a sequence's input errors: every fault names the sequence file and, where
//! the field is in the text, its line and column.

use super::locate::{field_name, locate_in_entry, locate_top};
use vilcap_scene::{InputError, InputErrorKind};

/// The sequence text and its name, for placing faults.
#[derive(Clone, Copy)]
pub struct Faults<'a> {
    pub text: &'a str,
    pub file: &'a str,
}

impl<'a> Faults<'a> {
    /// A fault in a top-level key.
    pub fn top(&self, kind: InputErrorKind, key: &str, reason: impl Into<String>) -> InputError {
        InputError::new(kind, self.file, reason).at(locate_top(self.text, key)).field(key)
    }

    /// A fault in `key` of entry `index` of `[[table]]`.
    pub fn entry(&self, kind: InputErrorKind, table: &str, index: usize, key: &str, reason: impl Into<String>) -> InputError {
        InputError::new(kind, self.file, reason)
            .at(locate_in_entry(self.text, table, index, key))
            .field(field_name(table, Some(index), key))
    }

    /// A fault of the whole file (nothing to point at).
    pub fn whole(&self, kind: InputErrorKind, reason: impl Into<String>) -> InputError {
        InputError::new(kind, self.file, reason)
    }
}
