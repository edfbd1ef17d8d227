//! When a still was taken, as its camera's clock said: EXIF DateTimeOriginal, refined by
//! SubSecTimeOriginal and placed by OffsetTimeOriginal where the camera wrote them.
//!
//! EXIF times are wall-clock readings of the camera, usually without a time zone, so
//! they order the shots of one camera but say nothing about the engine's clock. Hence a
//! type of its own rather than a `ClockTime`.

use std::cmp::Ordering;
use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CapturedAt {
    pub year: u16,
    pub month: u8,
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    pub second: u8,
    /// From SubSecTimeOriginal; zero where the camera wrote none (`has_subsec` says).
    pub nanos: u32,
    pub has_subsec: bool,
    /// Minutes east of UTC, from OffsetTimeOriginal, where present.
    pub offset_minutes: Option<i16>,
}

impl CapturedAt {
    /// Checks the ranges EXIF's parser leaves unchecked (month 13, second 61 …).
    pub fn is_valid(&self) -> bool {
        let days_in_month = match self.month {
            1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
            4 | 6 | 9 | 11 => 30,
            2 if is_leap(self.year as i64) => 29,
            2 => 28,
            _ => return false,
        };
        // A leap second (60) is legal in EXIF.
        (1..=days_in_month).contains(&self.day) && self.hour < 24 && self.minute < 60 && self.second <= 60 && self.nanos < 1_000_000_000
    }

    /// Seconds since 1970-01-01 00:00:00 on the camera's own (local) clock.
    pub fn camera_clock_secs(&self) -> f64 {
        let days = days_from_civil(self.year as i64, self.month as i64, self.day as i64);
        let secs = days * 86_400 + self.hour as i64 * 3600 + self.minute as i64 * 60 + self.second as i64;
        secs as f64 + self.nanos as f64 * 1e-9
    }

    /// Seconds since the Unix epoch in UTC, where the camera recorded its offset.
    pub fn utc_secs(&self) -> Option<f64> {
        self.offset_minutes.map(|m| self.camera_clock_secs() - m as f64 * 60.0)
    }

    /// Seconds from `earlier` to `self`: in UTC when both carry an offset, otherwise on
    /// the camera's clock (the same camera, the same zone).
    pub fn secs_since(&self, earlier: &CapturedAt) -> f64 {
        match (self.utc_secs(), earlier.utc_secs()) {
            (Some(a), Some(b)) => a - b,
            _ => self.camera_clock_secs() - earlier.camera_clock_secs(),
        }
    }
}

impl PartialOrd for CapturedAt {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        self.secs_since(other).partial_cmp(&0.0)
    }
}

impl fmt::Display for CapturedAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:04}-{:02}-{:02} {:02}:{:02}:{:02}", self.year, self.month, self.day, self.hour, self.minute, self.second)?;
        if self.has_subsec {
            write!(f, ".{:03}", self.nanos / 1_000_000)?;
        }
        if let Some(m) = self.offset_minutes {
            let sign = if m < 0 { '-' } else { '+' };
            write!(f, "{sign}{:02}:{:02}", m.unsigned_abs() / 60, m.unsigned_abs() % 60)?;
        }
        Ok(())
    }
}

fn is_leap(y: i64) -> bool {
    (y % 4 == 0 && y % 100 != 0) || y % 400 == 0
}

/// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(second: u8, nanos: u32, offset_minutes: Option<i16>) -> CapturedAt {
        CapturedAt { year: 2024, month: 3, day: 1, hour: 12, minute: 0, second, nanos, has_subsec: nanos > 0, offset_minutes }
    }

    #[test]
    fn the_epoch_and_a_known_date_count_the_right_seconds() {
        let epoch = CapturedAt { year: 1970, month: 1, day: 1, hour: 0, minute: 0, second: 0, nanos: 0, has_subsec: false, offset_minutes: None };
        assert_eq!(epoch.camera_clock_secs(), 0.0);
        // 2024-03-01 12:00:00 UTC is 1709294400 (leap February counted).
        assert_eq!(at(0, 0, Some(0)).utc_secs(), Some(1_709_294_400.0));
        assert_eq!(at(0, 0, Some(60)).utc_secs(), Some(1_709_294_400.0 - 3600.0));
    }

    #[test]
    fn subseconds_order_shots_within_one_second() {
        assert!(at(5, 250_000_000, None) < at(5, 500_000_000, None));
        assert!((at(6, 0, None).secs_since(&at(5, 250_000_000, None)) - 0.75).abs() < 1e-9);
    }

    #[test]
    fn impossible_dates_are_not_valid() {
        assert!(at(0, 0, None).is_valid());
        assert!(!CapturedAt { month: 2, day: 30, ..at(0, 0, None) }.is_valid());
        assert!(!CapturedAt { month: 13, ..at(0, 0, None) }.is_valid());
        assert!(!CapturedAt { hour: 24, ..at(0, 0, None) }.is_valid());
    }
}
