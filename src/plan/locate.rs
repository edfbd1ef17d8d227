//! Where a field of a sequence lives, and its name as messages write it
//! (`patterns[1].exposure_secs`). `find_key` counts a key's occurrences across all
//! tables of an array, which misplaces a key that only some entries have; here the
//! entry is found by its `[[name]]` header first, then the key inside it.

use vilcap_scene::input_error::{line_col, InputError, Location};
use vilcap_scene::InputErrorKind;

/// The field name messages use: `key`, `table.key` or `table[index].key`.
pub fn field_name(table: &str, index: Option<usize>, key: &str) -> String {
    match (table.is_empty(), index) {
        (true, _) => key.to_string(),
        (false, Some(i)) => format!("{table}[{i}].{key}"),
        (false, None) => format!("{table}.{key}"),
    }
}

/// The line and column of `key` in entry `index` of the array of tables `[[table]]`;
/// the entry's header where the key is absent (a missing key is still placed), and
/// `None` where the entry is not in the text at all.
pub fn locate_in_entry(text: &str, table: &str, index: usize, key: &str) -> Option<Location> {
    let mut seen: Option<usize> = None;
    let mut inside = false;
    let mut header: Option<usize> = None;
    let mut offset = 0usize;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        let indent = line.len() - trimmed.len();
        if let Some(name) = header_name(trimmed) {
            if inside {
                break;
            }
            if trimmed.starts_with("[[") && name == table {
                let n = seen.map_or(0, |n| n + 1);
                seen = Some(n);
                if n == index {
                    inside = true;
                    header = Some(offset + indent);
                }
            }
        } else if inside && line_key(trimmed).as_deref() == Some(key) {
            return Some(line_col(text, offset + indent));
        }
        offset += line.len();
    }
    header.map(|h| line_col(text, h))
}

/// The line and column of a top-level `key` (before the first table header).
pub fn locate_top(text: &str, key: &str) -> Option<Location> {
    let mut offset = 0usize;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if header_name(trimmed).is_some() {
            return None;
        }
        if line_key(trimmed).as_deref() == Some(key) {
            return Some(line_col(text, offset + line.len() - trimmed.len()));
        }
        offset += line.len();
    }
    None
}

/// Name an error's field in full: the parser reports a bare key (or none, for a bad
/// value) with a line; the table and entry around that line complete the name.
pub fn qualify(mut err: InputError, text: &str) -> InputError {
    let Some(loc) = err.location else { return err };
    let (table, index) = table_at_line(text, loc.line);
    let lines: Vec<&str> = text.lines().collect();
    let line_text = lines.get(loc.line.wrapping_sub(1)).copied().unwrap_or("");
    let bare = |f: &String| f.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    let key = if err.kind == InputErrorKind::MissingKey {
        // A missing key has no line of its own: the parser points at its table.
        if table.is_empty() {
            err.location = None;
        }
        err.field.clone().filter(bare)
    } else {
        // The key on the faulty line; the parser's guess can be a value (`"45"`).
        line_key(line_text.trim_start()).or_else(|| err.field.clone().filter(bare))
    };
    if let Some(key) = key {
        err.field = Some(field_name(&table, index, &key));
    } else if !table.is_empty() {
        err.field = Some(match index {
            Some(i) => format!("{table}[{i}]"),
            None => table,
        });
    }
    err
}

/// The table (and entry index, for arrays of tables) that line `line` (1-based) is in.
fn table_at_line(text: &str, line: usize) -> (String, Option<usize>) {
    let mut table = String::new();
    let mut index = None;
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for l in text.lines().take(line) {
        let trimmed = l.trim_start();
        if let Some(name) = header_name(trimmed) {
            table = name.to_string();
            if trimmed.starts_with("[[") {
                let n = counts.entry(table.clone()).or_insert(0);
                index = Some(*n);
                *n += 1;
            } else {
                index = None;
            }
        }
    }
    (table, index)
}

fn header_name(trimmed: &str) -> Option<&str> {
    let rest = trimmed.strip_prefix('[')?;
    Some(rest.trim_start_matches('[').split(']').next().unwrap_or("").trim())
}

/// The bare key a `key = value` line sets, if it is one.
fn line_key(trimmed: &str) -> Option<String> {
    let (k, _) = trimmed.split_once('=')?;
    let k = k.trim().trim_matches('"');
    (!k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')).then(|| k.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "a = 1\n[[s]]\nkind = \"grid\"\nx = 2\n[[s]]\nkind = \"views\"\n[[s]]\nx = 3\n";

    #[test]
    fn a_key_is_found_inside_its_entry_not_by_counting_occurrences() {
        // Entry 2 has the second `x` in the file; `find_key(.., 1)` would be right only by luck.
        assert_eq!(locate_in_entry(TEXT, "s", 2, "x"), Some(Location { line: 8, column: 1 }));
        assert_eq!(locate_in_entry(TEXT, "s", 1, "x"), Some(Location { line: 5, column: 1 }), "header when absent");
        assert_eq!(locate_in_entry(TEXT, "s", 3, "x"), None);
        assert_eq!(locate_top(TEXT, "a"), Some(Location { line: 1, column: 1 }));
    }

    #[test]
    fn a_bare_key_is_named_with_its_table_and_entry() {
        let e = InputError::new(InputErrorKind::WrongType, "f", "r").at(Some(Location { line: 8, column: 5 }));
        assert_eq!(qualify(e, TEXT).field.as_deref(), Some("s[2].x"));
    }
}
