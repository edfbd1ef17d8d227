//! Counting what a split could not show, and the split's error bound scanned over every
//! value the levels can hold.

use super::range::LevelRange;
use super::showable::Showable;
use super::split::{split_primary, PrimarySplit};

/// Out-of-gamut and clipped values over a frame or a pose, per primary (R, G, B).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SplitCounts {
    pub values: u64,
    pub out_of_gamut: [u64; 3],
    pub clipped: [u64; 3],
}

impl SplitCounts {
    pub fn add(&mut self, primary: usize, split: &PrimarySplit) {
        if primary == 0 {
            self.values += 1;
        }
        self.out_of_gamut[primary] += u64::from(split.out_of_gamut);
        self.clipped[primary] += u64::from(split.clipped);
    }

    pub fn merge(&mut self, other: &SplitCounts) {
        self.values += other.values;
        for c in 0..3 {
            self.out_of_gamut[c] += other.out_of_gamut[c];
            self.clipped[c] += other.clipped[c];
        }
    }
}

/// The worst error of the split over values up to `Σ_L 10^L`, in units of one local
/// step of the lowest level (the step of `ĝ` above the lowest level's drive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitErrorScan {
    pub values_tried: u64,
    pub max_error_local_steps: f64,
    pub worst_value: f64,
}

/// Scan, in f64, `samples_per_decade` log-spaced values per decade from `10^(L_min − 3)`
/// up to `Σ_L 10^L`, plus every value one level's drive shows exactly and its neighbours
/// a relative 10^-12 away (where a floor is most likely to go wrong), on every primary.
pub fn split_max_error_local_steps(range: &LevelRange, showable: &Showable, samples_per_decade: usize) -> SplitErrorScan {
    let mut scan = SplitErrorScan { values_tried: 0, max_error_local_steps: 0.0, worst_value: 0.0 };
    let top = range.capacity();
    let low = 10f64.powi(range.min - 3);
    let decades = (top / low).log10();
    let n = (decades * samples_per_decade as f64).ceil() as usize;
    let mut values: Vec<f64> = (0..=n).map(|i| (low * 10f64.powf(decades * i as f64 / n as f64)).min(top)).collect();
    for level in range.descending() {
        for k in 0..=255u8 {
            let v = 10f64.powi(level) * f64::from(showable.value(0, k));
            values.extend([v, v * (1.0 - 1e-12), v * (1.0 + 1e-12)]);
        }
    }
    values.push(top);
    for primary in 0..3 {
        for &q in &values {
            if !(q > 0.0) || q > top {
                continue;
            }
            let split = split_primary(q, primary, range, showable);
            let lowest_drive = split.drive_at(range, range.min);
            let step = f64::from(showable.step_above(primary, lowest_drive)).max(f64::from(f32::EPSILON));
            let error = (q - split.reconstruct(range, showable, primary)).abs();
            let in_steps = error / (10f64.powi(range.min) * step);
            scan.values_tried += 1;
            if in_steps > scan.max_error_local_steps {
                scan.max_error_local_steps = in_steps;
                scan.worst_value = q;
            }
        }
    }
    scan
}
