//! The EXIF a still carries that a capture needs: exposure, ISO, aperture and the time of
//! the shot, read with kamadak-exif from the TIFF/DNG or JPEG bytes.

use crate::capture_time::CapturedAt;
use crate::error::StillError;
use exif::{In, Tag, Value};
use std::io::Cursor;
use std::path::Path;

/// Where a frame's exposure came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExposureSource {
    /// The file's EXIF ExposureTime.
    Exif,
    /// The caller's `stated_exposure_secs`, because the file has no ExposureTime.
    Stated,
}

#[derive(Debug, Clone, PartialEq)]
pub struct StillExif {
    pub exposure_secs: f64,
    pub exposure_source: ExposureSource,
    /// PhotographicSensitivity (formerly ISOSpeedRatings), or ISOSpeed above 65534.
    pub iso: Option<u32>,
    pub f_number: Option<f64>,
    /// DateTimeOriginal with SubSecTimeOriginal and OffsetTimeOriginal where present.
    pub captured_at: Option<CapturedAt>,
}

/// What the caller needs the exposure for, so that its absence can be explained.
pub(crate) const EXPOSURE_WHY: &str = "every frame's counts are divided by its exposure, and a sequence checks it against \
     the plan step; pass stated_exposure_secs if the camera does not record it";

/// Reads the EXIF of a whole file's bytes. `stated_exposure_secs` stands in for a missing
/// ExposureTime only; a file that has one keeps its own.
pub(crate) fn read_exif(path: &Path, bytes: &[u8], stated_exposure_secs: Option<f64>) -> Result<StillExif, StillError> {
    let fields = parse(path, bytes)?;
    let get = |tag: Tag| fields.as_ref().and_then(|e| e.get_field(tag, In::PRIMARY));

    let (exposure_secs, exposure_source) = match get(Tag::ExposureTime) {
        Some(f) => (positive_rational(path, "ExposureTime", &f.value)?, ExposureSource::Exif),
        None => match stated_exposure_secs {
            Some(s) if s.is_finite() && s > 0.0 => (s, ExposureSource::Stated),
            Some(s) => {
                return Err(StillError::InvalidExif {
                    path: path.into(),
                    field: "ExposureTime",
                    value: format!("stated_exposure_secs = {s}"),
                    reason: "the file has no ExposureTime and the stated exposure is not a positive number of seconds".into(),
                })
            }
            None => return Err(StillError::MissingExif { path: path.into(), field: "ExposureTime", why: EXPOSURE_WHY.into() }),
        },
    };

    // Lenses without electronic contacts record 0 (or 0/0): that is "unknown", not f/0.
    let f_number = match get(Tag::FNumber) {
        Some(f) => match &f.value {
            Value::Rational(v) if v.first().is_some_and(|r| r.num > 0 && r.denom > 0) => Some(v[0].to_f64()),
            Value::Rational(_) => None,
            other => return Err(wrong_type(path, "FNumber", other)),
        },
        None => None,
    };

    // PhotographicSensitivity is a SHORT; EXIF 2.3 writes 65535 there and the true value
    // in ISOSpeed when it does not fit.
    let short_iso = get(Tag::PhotographicSensitivity).and_then(|f| f.value.get_uint(0));
    let long_iso = get(Tag::ISOSpeed).and_then(|f| f.value.get_uint(0));
    let iso = match (short_iso, long_iso) {
        (Some(65535), Some(l)) => Some(l),
        (Some(s), _) => Some(s),
        (None, l) => l,
    }
    .filter(|&v| v > 0);

    let captured_at = capture_time(path, get(Tag::DateTimeOriginal), get(Tag::SubSecTimeOriginal), get(Tag::OffsetTimeOriginal))?;

    Ok(StillExif { exposure_secs, exposure_source, iso, f_number, captured_at })
}

/// `None` when the file has no EXIF at all (a JPEG without APP1).
fn parse(path: &Path, bytes: &[u8]) -> Result<Option<exif::Exif>, StillError> {
    let mut reader = exif::Reader::new();
    // A maker note or a vendor IFD that kamadak-exif cannot parse must not cost us the
    // standard fields it did parse.
    reader.continue_on_error(true);
    match reader.read_from_container(&mut Cursor::new(bytes)) {
        Ok(e) => Ok(Some(e)),
        Err(exif::Error::NotFound(_)) => Ok(None),
        Err(e) => match e.distill_partial_result(|_ignored| {}) {
            Ok(e) => Ok(Some(e)),
            Err(e) => Err(StillError::Undecodable { path: path.into(), field: "EXIF".into(), reason: e.to_string() }),
        },
    }
}

fn positive_rational(path: &Path, field: &'static str, value: &Value) -> Result<f64, StillError> {
    let Value::Rational(v) = value else { return Err(wrong_type(path, field, value)) };
    let Some(r) = v.first() else {
        return Err(StillError::InvalidExif { path: path.into(), field, value: "(empty)".into(), reason: "no value".into() });
    };
    let secs = r.to_f64();
    if r.denom == 0 || !secs.is_finite() || secs <= 0.0 {
        return Err(StillError::InvalidExif {
            path: path.into(),
            field,
            value: format!("{}/{}", r.num, r.denom),
            reason: "not a positive number of seconds".into(),
        });
    }
    Ok(secs)
}

fn wrong_type(path: &Path, field: &'static str, value: &Value) -> StillError {
    StillError::InvalidExif { path: path.into(), field, value: format!("{value:?}"), reason: "not of the type EXIF defines for it".into() }
}

fn ascii(field: Option<&exif::Field>) -> Option<&[u8]> {
    match field.map(|f| &f.value) {
        Some(Value::Ascii(v)) => v.first().map(|s| s.as_slice()),
        _ => None,
    }
}

fn capture_time(
    path: &Path,
    original: Option<&exif::Field>,
    subsec: Option<&exif::Field>,
    offset: Option<&exif::Field>,
) -> Result<Option<CapturedAt>, StillError> {
    let Some(text) = ascii(original) else { return Ok(None) };
    let invalid = |reason: String| StillError::InvalidExif {
        path: path.into(),
        field: "DateTimeOriginal",
        value: String::from_utf8_lossy(text).into_owned(),
        reason,
    };
    let mut dt = match exif::DateTime::from_ascii(text) {
        Ok(dt) => dt,
        // "    :  :     :  :  " is the camera saying it does not know.
        Err(exif::Error::BlankValue(_)) => return Ok(None),
        Err(e) => return Err(invalid(e.to_string())),
    };
    if let Some(s) = ascii(subsec) {
        dt.parse_subsec(s).map_err(|e| StillError::InvalidExif {
            path: path.into(),
            field: "SubSecTimeOriginal",
            value: String::from_utf8_lossy(s).into_owned(),
            reason: e.to_string(),
        })?;
    }
    if let Some(o) = ascii(offset) {
        match dt.parse_offset(o) {
            Ok(()) | Err(exif::Error::BlankValue(_)) => {}
            Err(e) => {
                return Err(StillError::InvalidExif {
                    path: path.into(),
                    field: "OffsetTimeOriginal",
                    value: String::from_utf8_lossy(o).into_owned(),
                    reason: e.to_string(),
                })
            }
        }
    }
    let at = CapturedAt {
        year: dt.year,
        month: dt.month,
        day: dt.day,
        hour: dt.hour,
        minute: dt.minute,
        second: dt.second,
        nanos: dt.nanosecond.unwrap_or(0),
        has_subsec: dt.nanosecond.is_some(),
        offset_minutes: dt.offset,
    };
    if !at.is_valid() {
        return Err(invalid("not a calendar date and time".into()));
    }
    Ok(Some(at))
}
