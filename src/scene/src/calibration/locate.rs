//! Where a field is in a TOML text, by walking the parser's spanned tree along the
//! field's path: exact for nested and array tables, where `find_key` (one table name,
//! counted occurrences) would guess. A path that runs out (a missing key) gives the
//! place of the deepest part that exists.

use super::error::Segment;
use crate::input_error::{line_col, Location};
use toml::de::{DeTable, DeValue};

pub fn locate(text: &str, path: &[Segment]) -> Option<Location> {
    let root = DeTable::parse(text).ok()?;
    let mut best: Option<usize> = None;
    let mut table: Option<&DeTable> = Some(root.get_ref());
    let mut value: Option<&DeValue> = None;
    for seg in path {
        match seg {
            Segment::Key(k) => {
                let t = match (table, value) {
                    (Some(t), _) => t,
                    (None, Some(DeValue::Table(t))) => t,
                    _ => break,
                };
                let Some((key, v)) = t.iter().find(|(key, _)| key.get_ref().as_ref() == k.as_str()) else { break };
                best = Some(key.span().start);
                table = None;
                value = Some(v.get_ref());
            }
            Segment::Index(i) => {
                let Some(DeValue::Array(items)) = value else { break };
                let Some(item) = items.get(*i) else { break };
                best = Some(item.span().start);
                table = None;
                value = Some(item.get_ref());
            }
        }
    }
    best.map(|offset| line_col(text, offset))
}
