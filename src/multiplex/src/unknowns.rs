//! The unknowns `i_{l,L}` of a pose (region `l`, level `L`) and the pose image's
//! coefficients `c_{l,L} = 10^L / S_l` (image-formation.md, Multiplexing): `H = Σ c·i`.

use std::ops::RangeInclusive;

use nalgebra::DVector;

/// Regions `0..region_count` × levels `level_min..=level_max`. Unknown index
/// `u = region · level_count + (level − level_min)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownSpace {
    region_count: usize,
    level_min: i32,
    level_max: i32,
}

/// One unknown: the object lit by `region` at `level`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unknown {
    pub region: usize,
    pub level: i32,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum UnknownsError {
    #[error("region_count: must be at least 1")]
    NoRegions,
    #[error("levels: level_min {level_min} > level_max {level_max}")]
    EmptyLevels { level_min: i32, level_max: i32 },
    #[error("levels {level_min}..={level_max}: 10^L must be a finite positive number")]
    LevelOutOfRange { level_min: i32, level_max: i32 },
    #[error("region_full_scale: {given} values for {expected} regions")]
    FullScaleCount { given: usize, expected: usize },
    #[error("region_full_scale[{region}] = {value}: must be finite and > 0")]
    BadFullScale { region: usize, value: f64 },
    #[error("coefficients: {given} values for {expected} unknowns")]
    CoefficientCount { given: usize, expected: usize },
    #[error("coefficients[{index}] = {value}: must be finite")]
    BadCoefficient { index: usize, value: f64 },
}

impl UnknownSpace {
    pub fn new(region_count: usize, level_min: i32, level_max: i32) -> Result<Self, UnknownsError> {
        if region_count == 0 {
            return Err(UnknownsError::NoRegions);
        }
        if level_min > level_max {
            return Err(UnknownsError::EmptyLevels {
                level_min,
                level_max,
            });
        }
        // 10^L must stay a normal f64 so c and its products stay meaningful.
        if level_min < -300 || level_max > 300 {
            return Err(UnknownsError::LevelOutOfRange {
                level_min,
                level_max,
            });
        }
        Ok(Self {
            region_count,
            level_min,
            level_max,
        })
    }

    pub fn region_count(&self) -> usize {
        self.region_count
    }

    pub fn level_min(&self) -> i32 {
        self.level_min
    }

    pub fn level_max(&self) -> i32 {
        self.level_max
    }

    pub fn levels(&self) -> RangeInclusive<i32> {
        self.level_min..=self.level_max
    }

    pub fn level_count(&self) -> usize {
        (self.level_max - self.level_min) as usize + 1
    }

    pub fn unknown_count(&self) -> usize {
        self.region_count * self.level_count()
    }

    /// The index of `(region, level)`, or `None` outside the space.
    pub fn index(&self, region: usize, level: i32) -> Option<usize> {
        (region < self.region_count && self.levels().contains(&level))
            .then(|| region * self.level_count() + (level - self.level_min) as usize)
    }

    pub fn unknown(&self, index: usize) -> Option<Unknown> {
        (index < self.unknown_count()).then(|| Unknown {
            region: index / self.level_count(),
            level: self.level_min + (index % self.level_count()) as i32,
        })
    }
}

/// The unknowns and the coefficients that make `H` from them.
#[derive(Debug, Clone, PartialEq)]
pub struct HdrTarget {
    space: UnknownSpace,
    coefficients: DVector<f64>,
    /// Per unknown: known to be zero (empty; none when not given).
    empty: Vec<bool>,
}

impl HdrTarget {
    /// `c_{l,L} = 10^L / S_l`, with `S_l = region_full_scale[l]` the screen radiance a
    /// level value of 1 stands for in region `l`.
    pub fn new(space: UnknownSpace, region_full_scale: &[f64]) -> Result<Self, UnknownsError> {
        if region_full_scale.len() != space.region_count() {
            return Err(UnknownsError::FullScaleCount {
                given: region_full_scale.len(),
                expected: space.region_count(),
            });
        }
        if let Some((region, &value)) = region_full_scale
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s > 0.0))
        {
            return Err(UnknownsError::BadFullScale { region, value });
        }
        let coefficients = DVector::from_fn(space.unknown_count(), |u, _| {
            let Unknown { region, level } = space.unknown(u).expect("index below unknown_count");
            10f64.powi(level) / region_full_scale[region]
        });
        Ok(Self {
            space,
            coefficients,
            empty: Vec::new(),
        })
    }

    /// Any other linear combination of the unknowns (for diagnostics: one component,
    /// or regions re-weighted after the capture).
    pub fn from_coefficients(
        space: UnknownSpace,
        coefficients: DVector<f64>,
    ) -> Result<Self, UnknownsError> {
        if coefficients.len() != space.unknown_count() {
            return Err(UnknownsError::CoefficientCount {
                given: coefficients.len(),
                expected: space.unknown_count(),
            });
        }
        if let Some((index, &value)) = coefficients
            .iter()
            .enumerate()
            .find(|(_, c)| !c.is_finite())
        {
            return Err(UnknownsError::BadCoefficient { index, value });
        }
        Ok(Self {
            space,
            coefficients,
            empty: Vec::new(),
        })
    }

    /// The unknowns known to be zero here: (region, level) pairs that show nothing at
    /// this pose (image-formation.md: "a (region, level) pair that shows nothing is not
    /// captured"). A design need not separate them, and lighting them only costs
    /// frames: the prediction leaves their columns out.
    pub fn with_empty_unknowns(mut self, empty: Vec<bool>) -> Result<Self, UnknownsError> {
        if empty.len() != self.space.unknown_count() {
            return Err(UnknownsError::CoefficientCount { given: empty.len(), expected: self.space.unknown_count() });
        }
        self.empty = empty;
        Ok(self)
    }

    /// Whether unknown `u` is known to be zero.
    pub fn is_empty_unknown(&self, u: usize) -> bool {
        self.empty.get(u).copied().unwrap_or(false)
    }

    /// The unknowns the pose image depends on (all but the known-zero ones).
    pub fn active_unknowns(&self) -> Vec<usize> {
        (0..self.space.unknown_count()).filter(|u| !self.is_empty_unknown(*u)).collect()
    }

    pub fn space(&self) -> &UnknownSpace {
        &self.space
    }

    pub fn coefficients(&self) -> &DVector<f64> {
        &self.coefficients
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_round_trip_and_coefficients_follow_the_levels() {
        let space = UnknownSpace::new(3, -2, 3).unwrap();
        assert_eq!(space.unknown_count(), 18);
        for u in 0..18 {
            let unknown = space.unknown(u).unwrap();
            assert_eq!(space.index(unknown.region, unknown.level), Some(u));
        }
        assert_eq!(space.index(3, 0), None);
        assert_eq!(space.index(0, 4), None);
        let target = HdrTarget::new(space, &[1.0, 2.0, 0.5]).unwrap();
        let c = target.coefficients();
        assert!((c[space.index(1, 3).unwrap()] - 500.0).abs() < 1e-12);
        assert!((c[space.index(2, -2).unwrap()] - 0.02).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_named() {
        assert_eq!(UnknownSpace::new(0, 0, 1), Err(UnknownsError::NoRegions));
        let space = UnknownSpace::new(2, 0, 1).unwrap();
        assert_eq!(
            HdrTarget::new(space, &[1.0, -1.0]),
            Err(UnknownsError::BadFullScale {
                region: 1,
                value: -1.0
            })
        );
        assert!(matches!(
            HdrTarget::new(space, &[1.0]),
            Err(UnknownsError::FullScaleCount {
                given: 1,
                expected: 2
            })
        ));
    }
}
