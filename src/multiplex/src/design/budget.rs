//! Comparing designs at an equal frame budget per pose, black frames counted in it.
//!
//! Rule: a unit design's lit frames (its own black frames are dropped) fit the budget
//! `F` as `k` whole repeats plus `F − k·n` black frames, for every `k ≥ 1` that leaves
//! at least `min_black_frames`. All such variants are returned and the chooser takes the
//! best: how many black frames a design wants depends on its weights (the
//! `N_black ≳ 10 (Σw)²/‖w‖²` rule), so no single split is right for every design.

use super::{Design, DesignError, DesignFrame};

pub fn frame_budget_variants(
    unit: &Design,
    frame_budget: usize,
    min_black_frames: usize,
    black_exposure_secs: f64,
) -> Result<Vec<Design>, DesignError> {
    let lit: Vec<&DesignFrame> = unit.frames.iter().filter(|f| !f.is_black()).collect();
    let region_count = match lit.first() {
        Some(frame) => frame.level_of_region.len(),
        None => {
            return Err(DesignError::DoesNotFit {
                budget: frame_budget,
                reason: format!("design {:?} lights nothing", unit.name),
            })
        }
    };
    if !(black_exposure_secs.is_finite() && black_exposure_secs > 0.0) {
        return Err(DesignError::BadExposure {
            design: unit.name.clone(),
            frame: 0,
            exposure_secs: black_exposure_secs,
        });
    }
    let n = lit.len();
    let max_repeats = frame_budget.saturating_sub(min_black_frames) / n;
    if max_repeats == 0 {
        return Err(DesignError::DoesNotFit {
            budget: frame_budget,
            reason: format!(
                "design {:?} needs {n} lit frames plus {min_black_frames} black",
                unit.name
            ),
        });
    }
    Ok((1..=max_repeats)
        .map(|repeats| {
            let black = frame_budget - repeats * n;
            let mut frames: Vec<DesignFrame> = (0..repeats)
                .flat_map(|_| lit.iter().map(|f| (*f).clone()))
                .collect();
            frames
                .extend((0..black).map(|_| DesignFrame::black(region_count, black_exposure_secs)));
            Design {
                name: format!("{} ×{repeats} + {black} black", unit.name),
                frames,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::all_regions_per_level_design;
    use crate::unknowns::UnknownSpace;

    #[test]
    fn every_split_fills_the_budget_exactly() {
        let space = UnknownSpace::new(4, 0, 1).unwrap();
        let unit = all_regions_per_level_design(&space, 1.0).unwrap();
        let variants = frame_budget_variants(&unit, 11, 2, 0.5).unwrap();
        assert_eq!(variants.len(), 4);
        for (i, v) in variants.iter().enumerate() {
            assert_eq!(v.frames.len(), 11);
            assert_eq!(v.lit_frame_count(), 2 * (i + 1));
            assert!(v.black_frame_count() >= 2);
        }
        assert!(frame_budget_variants(&unit, 3, 2, 0.5).is_err());
    }
}
