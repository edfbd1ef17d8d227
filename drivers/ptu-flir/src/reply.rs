//! Replies of the PTU ASCII protocol: lines ending in `\r\n`; `*` (done), `* <value>`
//! (terse), `* Current Pan position is 120` (verbose), `! <text>` (refused); with echo
//! on, the command comes first. Anything else on the line is not a reply (a power-on
//! banner, chatter, line noise) and is reported as noise for the caller to skip.

use crate::units::Resolution;
use vilcap_api::DeviceError;

/// Splits the byte stream at `\r\n`, keeping an unfinished line for the next read.
#[derive(Debug, Default)]
pub struct LineReader {
    pending: Vec<u8>,
}

impl LineReader {
    pub fn push(&mut self, bytes: &[u8]) {
        self.pending.extend_from_slice(bytes);
    }
    /// The next complete line, without its `\r\n`.
    pub fn next_line(&mut self) -> Option<String> {
        let end = self.pending.windows(2).position(|w| w == b"\r\n")?;
        let line: Vec<u8> = self.pending.drain(..end + 2).take(end).collect();
        Some(String::from_utf8_lossy(&line).into_owned())
    }
    /// Bytes received without a line end yet (reported when a reply never completes).
    pub fn unfinished(&self) -> String {
        String::from_utf8_lossy(&self.pending).into_owned()
    }
    pub fn clear(&mut self) {
        self.pending.clear();
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    /// `*` with what followed it, trimmed (empty for a plain acknowledgement).
    Done(String),
    /// `!` with its text, trimmed.
    Refused(String),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Line {
    Reply(Reply),
    /// Not a reply: skipped, and named if no reply comes.
    Noise(String),
}

/// Classify one line, stripping the echo of `sent` (the command text without its
/// delimiter) if the unit repeated it. Echo is tolerated whether or not it is on, so
/// the driver copes with the unit's settings before `ED` takes effect.
pub fn parse_line(line: &str, sent: &str) -> Line {
    let mut rest = line.trim_start();
    if !sent.is_empty() {
        if let Some(stripped) = rest.strip_prefix(sent) {
            rest = stripped;
        }
    }
    // An echoed CR or LF delimiter stays inside the line; it is whitespace here.
    let rest = rest.trim_matches(|c: char| c.is_whitespace());
    if let Some(body) = rest.strip_prefix('*') {
        Line::Reply(Reply::Done(body.trim().to_string()))
    } else if let Some(body) = rest.strip_prefix('!') {
        Line::Reply(Reply::Refused(body.trim().to_string()))
    } else {
        Line::Noise(line.to_string())
    }
}

fn tokens(text: &str) -> impl Iterator<Item = &str> {
    text.split_whitespace().map(|t| t.trim_matches(|c: char| matches!(c, ',' | ';' | ':' | '(' | ')')))
}

/// The first whole number in a reply: `120` in both `120` and `Current Pan position
/// is 120`. Verbose wording differs between firmware, the number does not.
pub fn first_integer(text: &str) -> Option<i64> {
    tokens(text).find_map(|t| t.parse::<i64>().ok())
}

/// The first number in a reply (`185.1428 seconds arc per position`).
pub fn first_number(text: &str) -> Option<f64> {
    tokens(text).find_map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
}

/// Which axis a refusal text names, for the error's quantity.
fn axis_named(lower: &str) -> &'static str {
    if lower.contains("tilt") {
        "tilt"
    } else {
        "pan"
    }
}

/// A `!` reply as a typed error. Limit refusals (`Maximum allowable Pan position is
/// 3091`, `Pan speed cannot exceed 600 pos/sec`) become [`DeviceError::Limit`] in
/// degrees when the resolution is known (positions before configuration); anything
/// else is [`DeviceError::DeviceReported`] with the unit's text (the ASCII protocol
/// has no error numbers: code 0).
pub fn refusal_error(device: &str, text: &str, requested_positions: Option<i64>, resolution: Option<Resolution>) -> DeviceError {
    let lower = text.to_ascii_lowercase();
    let axis = axis_named(&lower);
    let bound = first_number(text);
    let (unit, scale) = match resolution {
        Some(r) => ("deg", r.rad_per_position().to_degrees()),
        None => ("positions", 1.0),
    };
    let requested = requested_positions.map(|p| p as f64 * scale).unwrap_or(f64::NAN);
    let limit = |quantity: String, min: f64, max: f64| DeviceError::Limit { device: device.to_string(), quantity, requested, min, max };
    match bound {
        Some(b) if lower.contains("maximum allowable") => limit(format!("{axis}_{unit}"), f64::NEG_INFINITY, b * scale),
        Some(b) if lower.contains("minimum allowable") => limit(format!("{axis}_{unit}"), b * scale, f64::INFINITY),
        Some(b) if lower.contains("speed cannot exceed") => limit(format!("{axis}_speed_{unit}_per_sec"), 0.0, b * scale),
        _ => DeviceError::DeviceReported { device: device.to_string(), code: 0, message: text.to_string() },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_split_at_crlf_and_keep_the_unfinished_rest() {
        let mut r = LineReader::default();
        r.push(b"Initializing...\r\n* 12");
        assert_eq!(r.next_line().as_deref(), Some("Initializing..."));
        assert_eq!(r.next_line(), None);
        r.push(b"0\r\n");
        assert_eq!(r.next_line().as_deref(), Some("* 120"));
        assert_eq!(r.unfinished(), "");
    }

    #[test]
    fn terse_verbose_and_echoed_replies_parse_alike() {
        assert_eq!(parse_line("*", "PP100"), Line::Reply(Reply::Done(String::new())));
        assert_eq!(parse_line("* 120", "PP"), Line::Reply(Reply::Done("120".into())));
        let verbose = parse_line("* Current Pan position is 120", "PP");
        assert_eq!(verbose, Line::Reply(Reply::Done("Current Pan position is 120".into())));
        assert_eq!(parse_line("PP * 120", "PP"), Line::Reply(Reply::Done("120".into())));
        assert_eq!(parse_line("PP\r* 120", "PP"), Line::Reply(Reply::Done("120".into())), "echoed CR delimiter");
        assert_eq!(parse_line("PP1200 ! Maximum allowable Pan position is 3091", "PP1200"), Line::Reply(Reply::Refused("Maximum allowable Pan position is 3091".into())));
        assert_eq!(parse_line("Initializing...", "PP"), Line::Noise("Initializing...".into()));
        // Another command's echoed reply is not ours.
        assert!(matches!(parse_line("TP * 5", "PP"), Line::Noise(_)));
    }

    #[test]
    fn numbers_are_found_in_terse_and_verbose_wording() {
        assert_eq!(first_integer("Current Pan position is -120"), Some(-120));
        assert_eq!(first_integer("120"), Some(120));
        assert_eq!(first_integer("garbled"), None);
        assert_eq!(first_number("185.1428 seconds arc per position"), Some(185.1428));
    }

    #[test]
    fn limit_refusals_are_typed_and_others_keep_their_text() {
        let res = Resolution { arcsec_per_position: 3600.0 };
        match refusal_error("ptu", "Maximum allowable Pan position is 3091", Some(4000), Some(res)) {
            DeviceError::Limit { quantity, requested, max, .. } => {
                assert_eq!(quantity, "pan_deg");
                assert!((requested - 4000.0).abs() < 1e-9 && (max - 3091.0).abs() < 1e-9);
            }
            other => panic!("not a limit: {other:?}"),
        }
        match refusal_error("ptu", "Tilt speed cannot exceed 600 pos/sec", Some(900), None) {
            DeviceError::Limit { quantity, max, .. } => assert_eq!((quantity.as_str(), max), ("tilt_speed_positions_per_sec", 600.0)),
            other => panic!("not a limit: {other:?}"),
        }
        let e = refusal_error("ptu", "Illegal Command", None, None);
        assert_eq!(e.cause(), "device-reported");
        assert!(e.to_string().contains("Illegal Command"));
    }
}
