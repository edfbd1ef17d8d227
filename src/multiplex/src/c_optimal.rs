//! A c-optimal design: frame contents chosen to minimise the predicted pooled `var(H)`
//! for the coefficients `c` under the noise model, by deterministic coordinate exchange.
//!
//! The design space is the structured designs' own: `F` frames (the budget, black frames
//! included), each showing one level or nothing per region. Non-square designs are
//! natural here (there is no need for `F` to equal the number of unknowns, nor to
//! separate them: only `c` must lie in the rows' span). Each frame's exposure is its
//! own — the camera's maximum, cut by the saturation rule for what that frame shows: at
//! a fixed frame budget a longer exposure never raises a rate's variance
//! (`s/Δt + σ²/Δt²` falls with `Δt`), so the search requests the maximum for every frame
//! and lets the cut decide.
//!
//! Moves, in a fixed order, per frame: each region's entry set to each other value
//! (nothing, or each level), keeping the best value if it improves; then the whole
//! frame made black, or made a copy of another frame's contents, keeping the best.
//! Passes repeat until one improves by less than `min_relative_improvement`.

use crate::chooser::{choose, ChooseError};
use crate::design::{Design, DesignFrame};
use crate::noise::{NoiseModel, PixelSample};
use crate::prediction::{predict, Prediction, PredictionError};
use crate::unknowns::HdrTarget;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExchangeOptions {
    pub max_passes: usize,
    /// Bounds the work (each evaluation is one prediction).
    pub max_evaluations: usize,
    /// A pass that lowers `var(H)` by less than this fraction ends the search.
    pub min_relative_improvement: f64,
}

impl Default for ExchangeOptions {
    fn default() -> Self {
        Self {
            max_passes: 20,
            max_evaluations: 200_000,
            min_relative_improvement: 1e-6,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ExchangeOutcome {
    pub design: Design,
    pub prediction: Prediction,
    pub start_name: String,
    /// The start's pooled `var(H)` with every exposure requested at the maximum.
    pub start_var_h_pooled: f64,
    pub passes: usize,
    pub evaluations: usize,
    /// False when the search stopped at `max_passes` or `max_evaluations`.
    pub converged: bool,
}

struct Search<'a> {
    target: &'a HdrTarget,
    noise: &'a NoiseModel,
    samples: &'a [PixelSample],
    evaluations: usize,
    max_evaluations: usize,
}

impl Search<'_> {
    fn evaluate(&mut self, design: &Design) -> Option<f64> {
        self.evaluations += 1;
        predict(design, self.target, self.noise, self.samples)
            .ok()
            .map(|p| p.var_h_pooled)
    }

    fn exhausted(&self) -> bool {
        self.evaluations >= self.max_evaluations
    }

    /// Tries each candidate content for frame `j`; keeps the best if it beats `current`.
    fn best_of(
        &mut self,
        design: &mut Design,
        j: usize,
        candidates: Vec<Vec<Option<i32>>>,
        current: &mut f64,
    ) {
        let original = design.frames[j].level_of_region.clone();
        let mut best: Option<(f64, Vec<Option<i32>>)> = None;
        for candidate in candidates {
            if self.exhausted() {
                break;
            }
            if candidate == original {
                continue;
            }
            design.frames[j].level_of_region = candidate.clone();
            if let Some(value) = self.evaluate(design) {
                if value < *current && best.as_ref().is_none_or(|(b, _)| value < *b) {
                    best = Some((value, candidate));
                }
            }
        }
        match best {
            Some((value, content)) => {
                design.frames[j].level_of_region = content;
                *current = value;
            }
            None => design.frames[j].level_of_region = original,
        }
    }
}

/// Coordinate exchange from `start` (its frame count is the budget).
pub fn c_optimal_design(
    start: &Design,
    target: &HdrTarget,
    noise: &NoiseModel,
    samples: &[PixelSample],
    options: ExchangeOptions,
) -> Result<ExchangeOutcome, PredictionError> {
    let mut design = Design {
        name: format!("c-optimal from {}", start.name),
        frames: start
            .frames
            .iter()
            .map(|f| DesignFrame {
                level_of_region: f.level_of_region.clone(),
                exposure_secs: noise.max_exposure_secs,
            })
            .collect(),
    };
    let mut current = predict(&design, target, noise, samples)?.var_h_pooled;
    let start_var_h_pooled = current;
    let levels: Vec<Option<i32>> = std::iter::once(None)
        .chain(target.space().levels().map(Some))
        .collect();
    let regions = target.space().region_count();
    let mut search = Search {
        target,
        noise,
        samples,
        evaluations: 1,
        max_evaluations: options.max_evaluations,
    };
    let mut passes = 0;
    let mut converged = false;
    while passes < options.max_passes && !search.exhausted() {
        passes += 1;
        let before = current;
        for j in 0..design.frames.len() {
            for region in 0..regions {
                let base = design.frames[j].level_of_region.clone();
                let candidates = levels
                    .iter()
                    .map(|&value| {
                        let mut c = base.clone();
                        c[region] = value;
                        c
                    })
                    .collect();
                search.best_of(&mut design, j, candidates, &mut current);
            }
            let mut whole_frame = vec![vec![None; regions]];
            for other in 0..design.frames.len() {
                let content = &design.frames[other].level_of_region;
                if other != j && !whole_frame.contains(content) {
                    whole_frame.push(content.clone());
                }
            }
            search.best_of(&mut design, j, whole_frame, &mut current);
        }
        if before - current < options.min_relative_improvement * before {
            converged = !search.exhausted();
            break;
        }
    }
    let prediction = predict(&design, target, noise, samples)?;
    Ok(ExchangeOutcome {
        design,
        prediction,
        start_name: start.name.clone(),
        start_var_h_pooled,
        passes,
        evaluations: search.evaluations,
        converged,
    })
}

/// Starts the exchange from the best of `candidates` (as `choose` ranks them).
pub fn c_optimal_from_best(
    candidates: &[Design],
    target: &HdrTarget,
    noise: &NoiseModel,
    samples: &[PixelSample],
    options: ExchangeOptions,
) -> Result<ExchangeOutcome, ChooseError> {
    let best = choose(candidates, target, noise, samples)?;
    c_optimal_design(&best.design, target, noise, samples, options).map_err(|e| {
        ChooseError::NoneFeasible {
            reasons: vec![e.to_string()],
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{all_regions_per_level_design, frame_budget_variants};
    use crate::unknowns::UnknownSpace;

    fn problem() -> (HdrTarget, NoiseModel, Vec<PixelSample>) {
        let space = UnknownSpace::new(2, 0, 1).unwrap();
        let target = HdrTarget::new(space, &[1.0, 1.0]).unwrap();
        let noise = NoiseModel {
            dark_current_e_per_s: 2.0,
            read_noise_e: 8.0,
            electrons_per_count: 1.0,
            full_well_e: 5_000.0,
            max_exposure_secs: 1.0,
            full_well_fill_fraction: 0.8,
        };
        // Region 1 at level 1 is a highlight at the first sample.
        let samples = vec![
            PixelSample {
                component_rates_e_per_s: vec![50.0, 20.0, 60.0, 30_000.0],
                black_rate_e_per_s: 3.0,
            },
            PixelSample {
                component_rates_e_per_s: vec![40.0, 25.0, 45.0, 15.0],
                black_rate_e_per_s: 3.0,
            },
        ];
        (target, noise, samples)
    }

    /// Every design of 4 frames over 2 regions × {nothing, 0, 1} (9⁴ = 6561): the
    /// exchange must reach the brute-force optimum, or come within 2 % of it.
    #[test]
    fn exchange_reaches_the_brute_force_optimum_on_a_small_problem() {
        let (target, noise, samples) = problem();
        let values = [None, Some(0), Some(1)];
        let frames = 4;
        let mut best = f64::INFINITY;
        for code in 0..9usize.pow(frames as u32) {
            let design = Design {
                name: "enumerated".into(),
                frames: (0..frames)
                    .map(|j| {
                        let digit = code / 9usize.pow(j as u32) % 9;
                        DesignFrame {
                            level_of_region: vec![values[digit % 3], values[digit / 3]],
                            exposure_secs: 1.0,
                        }
                    })
                    .collect(),
            };
            if let Ok(p) = predict(&design, &target, &noise, &samples) {
                best = best.min(p.var_h_pooled);
            }
        }
        let unit = all_regions_per_level_design(target.space(), 1.0).unwrap();
        let starts = frame_budget_variants(&unit, frames, 1, 1.0).unwrap();
        let outcome = c_optimal_from_best(
            &starts,
            &target,
            &noise,
            &samples,
            ExchangeOptions::default(),
        )
        .unwrap();
        println!(
            "brute force {best:.4}, exchange {:.4} from {:.4}",
            outcome.prediction.var_h_pooled, outcome.start_var_h_pooled
        );
        assert!(outcome.prediction.var_h_pooled >= best * (1.0 - 1e-12));
        assert!(outcome.prediction.var_h_pooled <= best * 1.02);
        assert!(outcome.converged);
    }

    #[test]
    fn exchange_is_deterministic_and_never_worse_than_its_start() {
        let (target, noise, samples) = problem();
        let unit = all_regions_per_level_design(target.space(), 1.0).unwrap();
        let start = frame_budget_variants(&unit, 8, 1, 1.0).unwrap().remove(1);
        let first = c_optimal_design(
            &start,
            &target,
            &noise,
            &samples,
            ExchangeOptions::default(),
        )
        .unwrap();
        let second = c_optimal_design(
            &start,
            &target,
            &noise,
            &samples,
            ExchangeOptions::default(),
        )
        .unwrap();
        assert_eq!(first, second);
        assert!(first.prediction.var_h_pooled <= first.start_var_h_pooled);
        assert_eq!(first.design.frames.len(), 8);
        // Bounded work stops early and says so.
        let bounded = ExchangeOptions {
            max_evaluations: 5,
            ..ExchangeOptions::default()
        };
        let stopped = c_optimal_design(&start, &target, &noise, &samples, bounded).unwrap();
        assert!(!stopped.converged);
        assert!(stopped.evaluations <= 5);
    }
}
