//! The exposure levels a capture uses: consecutive integers `L_min ..= L_max`, level `L`
//! standing for `10^L` times the region's scale.

use thiserror::Error;

use super::split::MAX_LEVELS;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LevelRange {
    pub min: i32,
    pub max: i32,
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LevelRangeError {
    #[error("levels: lowest level {min} is above the highest {max}")]
    Inverted { min: i32, max: i32 },
    #[error("levels: {count} levels ({min} ..= {max}); at most {MAX_LEVELS}")]
    TooMany { min: i32, max: i32, count: i64 },
    #[error("levels: {level} is outside ±30 (10^L would not be a usable f32 scale)")]
    OutOfScale { level: i32 },
}

impl LevelRange {
    pub fn new(min: i32, max: i32) -> Result<LevelRange, LevelRangeError> {
        if min > max {
            return Err(LevelRangeError::Inverted { min, max });
        }
        for level in [min, max] {
            if level.abs() > 30 {
                return Err(LevelRangeError::OutOfScale { level });
            }
        }
        let count = i64::from(max) - i64::from(min) + 1;
        if count > MAX_LEVELS as i64 {
            return Err(LevelRangeError::TooMany { min, max, count });
        }
        Ok(LevelRange { min, max })
    }

    pub fn count(&self) -> usize {
        (self.max - self.min + 1) as usize
    }

    /// Levels from the highest down, the order the split visits them.
    pub fn descending(&self) -> impl Iterator<Item = i32> {
        (self.min..=self.max).rev()
    }

    pub fn index_of(&self, level: i32) -> Option<usize> {
        (self.min..=self.max).contains(&level).then(|| (level - self.min) as usize)
    }

    /// `Σ_L 10^L`: the largest value the levels reconstruct.
    pub fn capacity(&self) -> f64 {
        (self.min..=self.max).map(|l| 10f64.powi(l)).sum()
    }
}
