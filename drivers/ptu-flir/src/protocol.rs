//! Command formatting for the PTU ASCII protocol: `<CMD>[value]<delim>`, a query when
//! the value is absent. Real drivers use space, CR or LF as the delimiter; the unit
//! accepts all three, so the choice is configuration, not protocol.

/// What ends a command on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Delimiter {
    /// `PP1200 ` (what the vendor's manual types at a terminal).
    #[default]
    Space,
    /// `PP1200\r`.
    Cr,
    /// `PP1200\n`.
    Lf,
}

impl Delimiter {
    pub fn byte(self) -> u8 {
        match self {
            Delimiter::Space => b' ',
            Delimiter::Cr => b'\r',
            Delimiter::Lf => b'\n',
        }
    }
}

/// One command as text without its delimiter (`PP1200`, `PP`, `PHO`): this is also
/// what an echoing unit repeats in front of its reply, so the reader strips it.
pub fn command_text(command: &str, value: Option<&str>) -> String {
    match value {
        Some(v) => format!("{command}{v}"),
        None => command.to_string(),
    }
}

/// The bytes that go on the wire for one command.
pub fn format_command(command: &str, value: Option<&str>, delimiter: Delimiter) -> Vec<u8> {
    let mut bytes = command_text(command, value).into_bytes();
    bytes.push(delimiter.byte());
    bytes
}

/// A set command with an integer argument (`PP-50`).
pub fn format_set(command: &str, value: i64, delimiter: Delimiter) -> Vec<u8> {
    format_command(command, Some(&value.to_string()), delimiter)
}

/// A query (`PP `).
pub fn format_query(command: &str, delimiter: Delimiter) -> Vec<u8> {
    format_command(command, None, delimiter)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_and_queries_are_formatted_with_each_delimiter() {
        assert_eq!(format_set("PP", 1200, Delimiter::Space), b"PP1200 ");
        assert_eq!(format_set("TP", -50, Delimiter::Cr), b"TP-50\r");
        assert_eq!(format_query("PP", Delimiter::Space), b"PP ");
        assert_eq!(format_query("V", Delimiter::Lf), b"V\n");
        assert_eq!(format_command("PH", Some("O"), Delimiter::Space), b"PHO ");
    }
}
