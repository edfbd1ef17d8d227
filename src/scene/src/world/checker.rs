//! One way for every world check to say what is wrong: an `InputError` naming the
//! file, the field as written (`world.screen.reflectance_fraction`) and, where the
//! text has it, its line and column. A field left at its default has no place of its
//! own; the error points at its table's header instead.

use crate::input_error::{find_key, line_col, InputError, InputErrorKind, Location};

pub(crate) type Checked = Result<(), InputError>;

#[derive(Clone, Copy)]
pub(crate) struct Checker<'a> {
    pub text: &'a str,
    pub source: &'a str,
}

impl Checker<'_> {
    pub fn err(&self, kind: InputErrorKind, table: &str, key: &str, reason: impl Into<String>) -> InputError {
        let field = if table.is_empty() { key.to_string() } else { format!("{table}.{key}") };
        // A key that is itself a table (`[world.cameras.cam0]`) is found by its header.
        let location = find_key(self.text, table, key, 0)
            .or_else(|| find_table(self.text, &format!("{table}.{key}")))
            .or_else(|| find_table(self.text, table));
        InputError::new(kind, self.source, reason).at(location).field(field)
    }

    /// An error at `[[table]]` entry `index`'s key (the rig's `cameras[i]`).
    pub fn err_entry(&self, kind: InputErrorKind, table: &str, index: usize, key: &str, reason: impl Into<String>) -> InputError {
        InputError::new(kind, self.source, reason)
            .at(find_key(self.text, table, key, index))
            .field(format!("{table}[{index}].{key}"))
    }

    fn each(&self, table: &str, key: &str, values: &[f64], bad: impl Fn(f64) -> Option<String>) -> Checked {
        for (i, &v) in values.iter().enumerate() {
            let why = if !v.is_finite() { Some(format!("{v} is not a finite number")) } else { bad(v) };
            if let Some(why) = why {
                let reason = if values.len() > 1 { format!("component {i}: {why}") } else { why };
                return Err(self.err(InputErrorKind::InvalidValue, table, key, reason));
            }
        }
        Ok(())
    }

    pub fn finite(&self, table: &str, key: &str, values: &[f64]) -> Checked {
        self.each(table, key, values, |_| None)
    }

    /// A physical quantity that cannot be below zero (a length, a time, light).
    pub fn non_negative(&self, table: &str, key: &str, values: &[f64]) -> Checked {
        self.each(table, key, values, |v| (v < 0.0).then(|| format!("{v} is negative; a physical quantity cannot be")))
    }

    pub fn positive(&self, table: &str, key: &str, values: &[f64]) -> Checked {
        self.each(table, key, values, |v| (v <= 0.0).then(|| format!("{v} must be positive")))
    }

    /// A share in [0, 1]; `why` says what the upper bound means here.
    pub fn fraction(&self, table: &str, key: &str, values: &[f64], why: &str) -> Checked {
        self.non_negative(table, key, values)?;
        self.each(table, key, values, |v| (v > 1.0).then(|| format!("{v} is above 1: {why}")))
    }

    /// A direction: finite and not zero.
    pub fn direction(&self, table: &str, key: &str, v: [f64; 3]) -> Checked {
        self.finite(table, key, &v)?;
        if v.iter().all(|c| *c == 0.0) {
            return Err(self.err(InputErrorKind::InvalidValue, table, key, "a direction cannot be zero"));
        }
        Ok(())
    }
}

/// The header line `[table]` (or `[[table]]`) of `table`.
pub(crate) fn find_table(text: &str, table: &str) -> Option<Location> {
    if table.is_empty() {
        return None;
    }
    let mut offset = 0usize;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix('[') {
            let name = rest.trim_start_matches('[').split(']').next().unwrap_or("").trim();
            if name == table {
                return Some(line_col(text, offset + line.len() - trimmed.len()));
            }
        }
        offset += line.len();
    }
    None
}
