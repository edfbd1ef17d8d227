//! Designs: what each frame of a pose shows (one level or nothing per region) and at
//! what requested exposure, and the 0/1 matrix `W̃` (frames × unknowns) they make.
//!
//! - `structured.rs`: the seed's block S-matrix scheme, levels by groups of regions
//!   (all regions per level, one at a time, groups of equal full scale).
//! - `saturation_groups.rs`: groups of regions that light together without the
//!   saturation cut (for a grouped all-regions design around a highlight).
//! - `budget.rs`: fitting a unit design into a pose's frame budget.
//!
//! A frame that shows nothing is a black frame: it measures the black light (and the
//! dark signal) that every other frame also sees, and is subtracted from them.

mod budget;
mod saturation_groups;
mod structured;

pub use budget::frame_budget_variants;
pub use saturation_groups::unsaturated_region_groups;
pub use structured::{
    all_regions_per_level_design, grouped_per_level_design, one_at_a_time_design,
    regions_grouped_by_full_scale, seed_s_matrix_design,
};

use nalgebra::DMatrix;

use crate::s_matrix::SMatrixError;
use crate::unknowns::UnknownSpace;

/// One frame: the level each region shows (`None`: dark), and the requested exposure.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignFrame {
    pub level_of_region: Vec<Option<i32>>,
    pub exposure_secs: f64,
}

impl DesignFrame {
    pub fn black(region_count: usize, exposure_secs: f64) -> Self {
        Self {
            level_of_region: vec![None; region_count],
            exposure_secs,
        }
    }

    pub fn is_black(&self) -> bool {
        self.level_of_region.iter().all(Option::is_none)
    }
}

/// A pose's frames, in capture order.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    pub name: String,
    pub frames: Vec<DesignFrame>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DesignError {
    #[error("design {design:?}: has no frames")]
    NoFrames { design: String },
    #[error("design {design:?}, frame {frame}: level_of_region has {given} entries for {expected} regions")]
    RegionCount {
        design: String,
        frame: usize,
        given: usize,
        expected: usize,
    },
    #[error("design {design:?}, frame {frame}, region {region}: level {level} is outside {level_min}..={level_max}")]
    LevelOutOfRange {
        design: String,
        frame: usize,
        region: usize,
        level: i32,
        level_min: i32,
        level_max: i32,
    },
    #[error(
        "design {design:?}, frame {frame}: exposure_secs = {exposure_secs} must be finite and > 0"
    )]
    BadExposure {
        design: String,
        frame: usize,
        exposure_secs: f64,
    },
    #[error("groups: {reason}")]
    BadGroups { reason: String },
    #[error("frame budget {budget}: {reason}")]
    DoesNotFit { budget: usize, reason: String },
    #[error(transparent)]
    SMatrix(#[from] SMatrixError),
}

impl Design {
    /// Every frame has one entry per region, levels in the space, a positive exposure.
    pub fn validate(&self, space: &UnknownSpace) -> Result<(), DesignError> {
        if self.frames.is_empty() {
            return Err(DesignError::NoFrames {
                design: self.name.clone(),
            });
        }
        for (frame, content) in self.frames.iter().enumerate() {
            if content.level_of_region.len() != space.region_count() {
                return Err(DesignError::RegionCount {
                    design: self.name.clone(),
                    frame,
                    given: content.level_of_region.len(),
                    expected: space.region_count(),
                });
            }
            if !(content.exposure_secs.is_finite() && content.exposure_secs > 0.0) {
                return Err(DesignError::BadExposure {
                    design: self.name.clone(),
                    frame,
                    exposure_secs: content.exposure_secs,
                });
            }
            for (region, level) in content.level_of_region.iter().enumerate() {
                if let Some(level) = *level {
                    if space.index(region, level).is_none() {
                        return Err(DesignError::LevelOutOfRange {
                            design: self.name.clone(),
                            frame,
                            region,
                            level,
                            level_min: space.level_min(),
                            level_max: space.level_max(),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// `W̃`: frames × unknowns, 1 where the frame shows that (region, level). Black
    /// frames are rows of zeros.
    pub fn matrix(&self, space: &UnknownSpace) -> Result<DMatrix<f64>, DesignError> {
        self.validate(space)?;
        let mut matrix = DMatrix::zeros(self.frames.len(), space.unknown_count());
        for (j, frame) in self.frames.iter().enumerate() {
            for (region, level) in frame.level_of_region.iter().enumerate() {
                if let Some(u) = level.and_then(|level| space.index(region, level)) {
                    matrix[(j, u)] = 1.0;
                }
            }
        }
        Ok(matrix)
    }

    pub fn black_frame_count(&self) -> usize {
        self.frames.iter().filter(|f| f.is_black()).count()
    }

    pub fn lit_frame_count(&self) -> usize {
        self.frames.len() - self.black_frame_count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_frames_are_named() {
        let space = UnknownSpace::new(2, -1, 1).unwrap();
        let frame = |levels: Vec<Option<i32>>, exposure_secs| DesignFrame {
            level_of_region: levels,
            exposure_secs,
        };
        let design = |frames| Design {
            name: "d".into(),
            frames,
        };
        assert!(matches!(
            design(vec![frame(vec![Some(0)], 1.0)]).matrix(&space),
            Err(DesignError::RegionCount {
                frame: 0,
                given: 1,
                expected: 2,
                ..
            })
        ));
        assert!(matches!(
            design(vec![
                frame(vec![None, None], 1.0),
                frame(vec![Some(2), None], 1.0)
            ])
            .matrix(&space),
            Err(DesignError::LevelOutOfRange {
                frame: 1,
                region: 0,
                level: 2,
                ..
            })
        ));
        assert!(matches!(
            design(vec![frame(vec![None, Some(1)], f64::NAN)]).matrix(&space),
            Err(DesignError::BadExposure { frame: 0, .. })
        ));
        assert!(matches!(
            design(vec![]).matrix(&space),
            Err(DesignError::NoFrames { .. })
        ));
        let w = design(vec![
            frame(vec![Some(-1), Some(1)], 1.0),
            frame(vec![None, None], 1.0),
        ])
        .matrix(&space)
        .unwrap();
        assert_eq!(
            w.row(0).iter().copied().collect::<Vec<_>>(),
            [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        );
        assert_eq!(w.row(1).sum(), 0.0);
    }
}
