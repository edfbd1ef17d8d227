//! UTC formatting from `SystemTime`, without a date crate: the records need only two
//! fixed formats, and Hinnant's civil-from-days is a dozen lines.

use std::time::{SystemTime, UNIX_EPOCH};

/// A UTC calendar instant, to the millisecond.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct UtcParts {
    pub year: i64,
    pub month: u32,
    pub day: u32,
    pub hour: u32,
    pub minute: u32,
    pub second: u32,
    pub millis: u32,
}

/// Days since 1970-01-01 → (year, month, day), proleptic Gregorian.
/// From H. Hinnant, "chrono-Compatible Low-Level Date Algorithms".
fn civil_from_days(days_since_epoch: i64) -> (i64, u32, u32) {
    let z = days_since_epoch + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let mp = (5 * day_of_year + 2) / 153;
    let day = (day_of_year - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

pub(crate) fn utc_parts(time: SystemTime) -> UtcParts {
    // A clock set before 1970 is a broken clock; clamp rather than fail a capture.
    let since_epoch = time.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = since_epoch.as_secs() as i64;
    let (year, month, day) = civil_from_days(secs.div_euclid(86_400));
    let secs_of_day = secs.rem_euclid(86_400) as u32;
    UtcParts {
        year,
        month,
        day,
        hour: secs_of_day / 3600,
        minute: secs_of_day / 60 % 60,
        second: secs_of_day % 60,
        millis: since_epoch.subsec_millis(),
    }
}

/// RFC 3339 with milliseconds: `2026-12-12T13:45:01.123Z`.
pub(crate) fn rfc3339_millis(time: SystemTime) -> String {
    let p = utc_parts(time);
    format!(
        "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z",
        p.year, p.month, p.day, p.hour, p.minute, p.second, p.millis
    )
}

/// Compact and lexically sortable, for folder names: `20261212T134501Z`.
pub(crate) fn compact_secs(time: SystemTime) -> String {
    let p = utc_parts(time);
    format!(
        "{:04}{:02}{:02}T{:02}{:02}{:02}Z",
        p.year, p.month, p.day, p.hour, p.minute, p.second
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn at(secs: u64, millis: u64) -> SystemTime {
        UNIX_EPOCH + Duration::from_millis(secs * 1000 + millis)
    }

    #[test]
    fn epoch_formats_as_1970() {
        assert_eq!(rfc3339_millis(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
        assert_eq!(compact_secs(UNIX_EPOCH), "19700101T000000Z");
    }

    #[test]
    fn known_instants_format_correctly() {
        // 2026-12-12T13:45:01Z, checked with `date -u -d @1797083101`.
        assert_eq!(
            rfc3339_millis(at(1_797_083_101, 123)),
            "2026-12-12T13:45:01.123Z"
        );
        assert_eq!(compact_secs(at(1_797_083_101, 999)), "20261212T134501Z");
        // A leap day, and the last second of a year.
        assert_eq!(
            rfc3339_millis(at(951_782_400, 0)),
            "2000-02-29T00:00:00.000Z"
        );
        assert_eq!(
            rfc3339_millis(at(1_704_067_199, 5)),
            "2023-12-31T23:59:59.005Z"
        );
    }
}
