//! Finding texels that are not radiance: NaN, ±∞ and negative values. A probe with
//! such texels is either refused ([`super::LatLongProbe::validate`]) or repaired
//! ([`super::LatLongProbe::sanitize`]) with a report of what was replaced; it is never
//! passed on silently, because one NaN texel turns every integral of the probe to NaN
//! and a negative one makes a projector drive value out of range.

use std::fmt;

/// Where a bad texel is: image row (0 = zenith), column (0 = u ≈ 0), channel (0 = R).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TexelPosition {
    pub row: usize,
    pub col: usize,
    pub channel: usize,
}

/// Counts of bad channel values, each with the first one in row-major order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TexelReport {
    pub nan_count: usize,
    pub first_nan: Option<TexelPosition>,
    pub infinite_count: usize,
    pub first_infinite: Option<TexelPosition>,
    pub negative_count: usize,
    pub first_negative: Option<TexelPosition>,
}

impl TexelReport {
    pub fn is_clean(&self) -> bool {
        self.nan_count == 0 && self.infinite_count == 0 && self.negative_count == 0
    }

    pub fn bad_count(&self) -> usize {
        self.nan_count + self.infinite_count + self.negative_count
    }

    /// Scans `rgb` (row-major, `width` texels a row).
    pub fn scan(rgb: &[[f32; 3]], width: usize) -> TexelReport {
        let mut report = TexelReport::default();
        for (i, texel) in rgb.iter().enumerate() {
            for (channel, &value) in texel.iter().enumerate() {
                let at = || TexelPosition {
                    row: i / width.max(1),
                    col: i % width.max(1),
                    channel,
                };
                if value.is_nan() {
                    report.nan_count += 1;
                    report.first_nan.get_or_insert_with(at);
                } else if value.is_infinite() {
                    report.infinite_count += 1;
                    report.first_infinite.get_or_insert_with(at);
                } else if value < 0.0 {
                    // -0.0 is not negative radiance: `< 0.0` is false for it.
                    report.negative_count += 1;
                    report.first_negative.get_or_insert_with(at);
                }
            }
        }
        report
    }
}

impl fmt::Display for TexelReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_clean() {
            return write!(f, "all texels finite and non-negative");
        }
        let mut parts = Vec::new();
        for (name, count, first) in [
            ("NaN", self.nan_count, self.first_nan),
            ("infinite", self.infinite_count, self.first_infinite),
            ("negative", self.negative_count, self.first_negative),
        ] {
            if let Some(p) = first {
                parts.push(format!(
                    "{count} {name} value(s), first at row {} col {} channel {}",
                    p.row, p.col, p.channel
                ));
            }
        }
        write!(f, "{}", parts.join("; "))
    }
}
