//! One primary of one pixel split into levels, from the pixel's own level down.
//!
//! The split works in the current level's units and carries the residual down by a
//! factor of ten: `t ← q·10^-L*`, then per level `k = ⌊min(t, 1)⌋_ĝ`, `t ← (t − ĝ_k)·10`.
//! No division, and every step is one correctly rounded operation, so the f32 version
//! here and `shaders/compose.wgsl` compute the same bits. f32 carries a rounding of
//! about `2^-24` of the pixel's own level into the levels below it (around 10^-8 of the
//! value: far below any noise, but more than a local step six decades down); the f64
//! version meets the bound of one local step of the lowest level for every value up to
//! `Σ_L 10^L`, and is what the planner's counts and the bench's figure use.

use super::range::LevelRange;
use super::showable::Showable;

/// Levels a split can hold (enough for 10^-8 … 10^7; a capture uses about six).
pub const MAX_LEVELS: usize = 16;

/// The arithmetic a split runs in: f32 (as on the GPU) or f64.
pub trait SplitFloat: Copy + PartialOrd + std::ops::Mul<Output = Self> + std::ops::Sub<Output = Self> {
    const ZERO: Self;
    const ONE: Self;
    const TEN: Self;
    fn from_showable(v: f32) -> Self;
    /// `10^level` in this precision (for f32: the nearest f32, as uploaded to the shader).
    fn pow10(level: i32) -> Self;
    fn to_f64(self) -> f64;
    fn is_finite(self) -> bool;
}

impl SplitFloat for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
    const TEN: f32 = 10.0;
    fn from_showable(v: f32) -> f32 {
        v
    }
    fn pow10(level: i32) -> f32 {
        10f64.powi(level) as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

impl SplitFloat for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    const TEN: f64 = 10.0;
    fn from_showable(v: f32) -> f64 {
        f64::from(v)
    }
    fn pow10(level: i32) -> f64 {
        10f64.powi(level)
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrimarySplit {
    /// Drive `k` per level, index 0 = `range.min`; 0 where the level shows nothing.
    pub drive: [u8; MAX_LEVELS],
    /// The value was negative (out of gamut) or not finite and was shown as 0.
    pub out_of_gamut: bool,
    /// The value exceeded `Σ_L 10^L` and its excess was dropped.
    pub clipped: bool,
}

impl PrimarySplit {
    fn empty() -> PrimarySplit {
        PrimarySplit { drive: [0; MAX_LEVELS], out_of_gamut: false, clipped: false }
    }

    pub fn drive_at(&self, range: &LevelRange, level: i32) -> u8 {
        range.index_of(level).map_or(0, |i| self.drive[i])
    }

    /// `Σ_L 10^L ĝ_{k_L}` in f64: what the levels together show.
    pub fn reconstruct(&self, range: &LevelRange, showable: &Showable, primary: usize) -> f64 {
        (range.min..=range.max)
            .map(|l| 10f64.powi(l) * f64::from(showable.value(primary, self.drive_at(range, l))))
            .sum()
    }
}

/// The largest `k` with `ĝ_k ≤ t`, by the shader's binary search.
fn floor_index<F: SplitFloat>(showable: &Showable, primary: usize, t: F) -> u8 {
    let table = &showable.tables[primary];
    let mut lo = 0usize;
    let mut step = table.len() / 2;
    while step > 0 {
        if F::from_showable(table[lo + step]) <= t {
            lo += step;
        }
        step /= 2;
    }
    lo as u8
}

/// The pixel's own level: the lowest `L` with `q ≤ 10^L`, else the top.
pub fn own_level<F: SplitFloat>(q: F, range: &LevelRange) -> i32 {
    (range.min..=range.max).find(|&l| q <= F::pow10(l)).unwrap_or(range.max)
}

/// Split `q` (this primary's value in full-drive units) into levels.
pub fn split_primary<F: SplitFloat>(q: F, primary: usize, range: &LevelRange, showable: &Showable) -> PrimarySplit {
    let mut out = PrimarySplit::empty();
    if !(q > F::ZERO) || !q.is_finite() {
        // Zero shows nothing; negative (out of gamut), NaN and infinite are refused here
        // and counted by the caller, never passed on as a drive.
        out.out_of_gamut = q.to_f64() != 0.0;
        return out;
    }
    let own = own_level(q, range);
    out.clipped = q.to_f64() > range.capacity() * (1.0 + 1e-9);
    let mut t = q * F::pow10(-own);
    for level in (range.min..=own).rev() {
        let shown = if t < F::ONE { t } else { F::ONE };
        let k = floor_index(showable, primary, shown);
        out.drive[(level - range.min) as usize] = k;
        t = (t - F::from_showable(showable.value(primary, k))) * F::TEN;
    }
    out
}

/// The seed's order, for comparison only: from the top level down, whatever the value.
pub fn split_primary_top_down<F: SplitFloat>(q: F, primary: usize, range: &LevelRange, showable: &Showable) -> PrimarySplit {
    let mut out = PrimarySplit::empty();
    if !(q > F::ZERO) || !q.is_finite() {
        out.out_of_gamut = q.to_f64() != 0.0;
        return out;
    }
    let mut t = q * F::pow10(-range.max);
    for level in range.descending() {
        let shown = if t < F::ONE { t } else { F::ONE };
        let k = floor_index(showable, primary, shown);
        out.drive[(level - range.min) as usize] = k;
        t = (t - F::from_showable(showable.value(primary, k))) * F::TEN;
    }
    out
}
