//! The candidate designs for a pose at one frame budget (black frames counted in it),
//! and the chooser over them: the seed's S-matrix scheme, all regions per level, one at
//! a time, all regions per level in groups that do not saturate, and the c-optimal
//! design found by coordinate exchange from each of them (image-formation.md,
//! Multiplexing: "choose by predicted var(H)"). The bench judges these against the
//! twin's measured `var(H)`; a capture chooses among the same ones per pose.

use crate::c_optimal::{c_optimal_design, ExchangeOptions};
use crate::chooser::{choose, ChooseError, Choice};
use crate::design::{
    all_regions_per_level_design, frame_budget_variants, one_at_a_time_design, seed_s_matrix_design, unsaturated_region_groups, Design, DesignError, DesignFrame,
};
use crate::noise::{NoiseModel, PixelSample};
use crate::prediction::PredictionError;
use crate::s_matrix::s_matrix;
use crate::unknowns::{HdrTarget, UnknownSpace};

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DesignKind {
    AllRegions,
    SeedSMatrix,
    OneAtATime,
    UnsaturatedGroups,
    COptimal,
}

impl DesignKind {
    pub const ALL: [DesignKind; 5] = [DesignKind::AllRegions, DesignKind::SeedSMatrix, DesignKind::OneAtATime, DesignKind::UnsaturatedGroups, DesignKind::COptimal];

    pub fn slug(self) -> &'static str {
        match self {
            DesignKind::AllRegions => "all_regions",
            DesignKind::SeedSMatrix => "seed_s_matrix",
            DesignKind::OneAtATime => "one_at_a_time",
            DesignKind::UnsaturatedGroups => "unsaturated_groups",
            DesignKind::COptimal => "c_optimal",
        }
    }

    /// The kind a slug names (the sequence file's spelling, `-` or `_`).
    pub fn from_slug(slug: &str) -> Option<DesignKind> {
        let s = slug.replace('-', "_");
        DesignKind::ALL.into_iter().find(|k| k.slug() == s)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub kind: DesignKind,
    pub design: Design,
}

/// How the candidates are built.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateOptions {
    /// Frames per pose, black frames included.
    pub frame_budget: usize,
    pub min_black_frames: usize,
    /// The seed's S-matrix order (regions per block); `None`: the largest order with an
    /// S-matrix not above the region count (no seed design below three regions).
    pub s_matrix_order: Option<usize>,
    /// Samples the exchange predicts over (a stride of them plus each unknown's
    /// brightest): every evaluation is a prediction.
    pub exchange_samples: usize,
    /// Which kinds to build; the c-optimal search starts from every structured one
    /// built.
    pub kinds: Vec<DesignKind>,
    pub exchange: ExchangeOptions,
}

impl CandidateOptions {
    pub fn new(frame_budget: usize, min_black_frames: usize) -> CandidateOptions {
        CandidateOptions { frame_budget, min_black_frames, s_matrix_order: None, exchange_samples: 800, kinds: DesignKind::ALL.to_vec(), exchange: ExchangeOptions::default() }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CandidateError {
    #[error("{kind}: {source}")]
    Design { kind: &'static str, source: DesignError },
    #[error("{kind}: {source}")]
    Choose { kind: &'static str, source: ChooseError },
    #[error("{kind}: {source}")]
    Prediction { kind: &'static str, source: PredictionError },
    #[error("no design fits: {0}")]
    NoneFits(String),
}

/// The largest order `m ≤ regions` with an S-matrix (`m ≡ 3 mod 4`).
pub fn seed_block_order(regions: usize) -> Option<usize> {
    (3..=regions).rev().find(|&m| m % 4 == 3 && s_matrix(m).is_ok())
}

/// A stride of the samples plus each unknown's brightest (so its saturation cuts are
/// the pool's).
fn exchange_samples(samples: &[PixelSample], count: usize) -> Vec<PixelSample> {
    let stride = samples.len().div_ceil(count.max(1)).max(1);
    let mut picked: Vec<usize> = (0..samples.len()).step_by(stride).collect();
    let unknowns = samples.first().map_or(0, |s| s.component_rates_e_per_s.len());
    for u in 0..unknowns {
        let brightest = (0..samples.len()).max_by(|&a, &b| samples[a].component_rates_e_per_s[u].total_cmp(&samples[b].component_rates_e_per_s[u]));
        picked.extend(brightest);
    }
    picked.sort_unstable();
    picked.dedup();
    picked.into_iter().map(|p| samples[p].clone()).collect()
}

/// All regions per level, each level's regions in the groups that light together at
/// the longest exposure without the saturation cut (`unsaturated_region_groups` on that
/// level alone: a highlight at the top level splits the top level only).
fn unsaturated_groups_design(target: &HdrTarget, noise: &NoiseModel, samples: &[PixelSample], exposure_secs: f64) -> Result<Design, DesignError> {
    let space = *target.space();
    let mut frames = Vec::new();
    for level in space.levels() {
        let Ok(level_space) = UnknownSpace::new(space.region_count(), level, level) else { continue };
        let level_samples: Vec<PixelSample> = samples
            .iter()
            .map(|s| PixelSample {
                component_rates_e_per_s: (0..space.region_count()).map(|region| space.index(region, level).map_or(0.0, |u| s.component_rates_e_per_s[u])).collect(),
                black_rate_e_per_s: s.black_rate_e_per_s,
            })
            .collect();
        let groups = unsaturated_region_groups(&level_space, noise, &level_samples).unwrap_or_else(|_| vec![(0..space.region_count()).collect()]);
        for group in groups {
            let mut level_of_region = vec![None; space.region_count()];
            for region in group {
                level_of_region[region] = Some(level);
            }
            frames.push(DesignFrame { level_of_region, exposure_secs });
        }
    }
    Ok(Design { name: "all regions per level in unsaturated groups".into(), frames })
}

/// Each structured kind's best split of the budget, then the c-optimal design: coordinate
/// exchange ends in a local optimum that depends on its start (splitting a region off a
/// level takes two moves, each useless alone), so it starts from every structured
/// candidate and keeps the best. A candidate identical in its frames to an earlier one is
/// left out; a kind that cannot fit the budget or make `H` here is left out too (the
/// chooser would reject it), and none fitting is the error.
pub fn candidate_designs(target: &HdrTarget, noise: &NoiseModel, samples: &[PixelSample], options: &CandidateOptions) -> Result<Vec<Candidate>, CandidateError> {
    let space = *target.space();
    let exposure_secs = noise.max_exposure_secs;
    let mut out: Vec<Candidate> = Vec::new();
    let mut why_not = Vec::new();
    for kind in options.kinds.iter().copied().filter(|k| *k != DesignKind::COptimal) {
        let unit = match kind {
            DesignKind::AllRegions => all_regions_per_level_design(&space, exposure_secs),
            DesignKind::SeedSMatrix => match options.s_matrix_order.or_else(|| seed_block_order(space.region_count())) {
                Some(m) => seed_s_matrix_design(&space, m, exposure_secs),
                None => {
                    why_not.push(format!("{}: {} regions admit no S-matrix block", kind.slug(), space.region_count()));
                    continue;
                }
            },
            DesignKind::OneAtATime => one_at_a_time_design(&space, exposure_secs),
            DesignKind::UnsaturatedGroups => unsaturated_groups_design(target, noise, samples, exposure_secs),
            DesignKind::COptimal => unreachable!("filtered above"),
        };
        let unit = unit.map_err(|source| CandidateError::Design { kind: kind.slug(), source })?;
        let variants = match frame_budget_variants(&unit, options.frame_budget, options.min_black_frames, exposure_secs) {
            Ok(v) => v,
            Err(e) => {
                why_not.push(format!("{}: {e}", kind.slug()));
                continue;
            }
        };
        match choose(&variants, target, noise, samples) {
            Ok(best) => push_distinct(&mut out, kind, best.design),
            Err(ChooseError::NoneFeasible { reasons }) => why_not.push(format!("{}: {}", kind.slug(), reasons.join("; "))),
            Err(source) => return Err(CandidateError::Choose { kind: kind.slug(), source }),
        }
    }
    if options.kinds.contains(&DesignKind::COptimal) && !out.is_empty() {
        let search_samples = exchange_samples(samples, options.exchange_samples);
        let mut best: Option<(f64, Design)> = None;
        for start in &out {
            let exchange = c_optimal_design(&start.design, target, noise, &search_samples, options.exchange)
                .map_err(|source| CandidateError::Prediction { kind: DesignKind::COptimal.slug(), source })?;
            let var_h = exchange.prediction.var_h_pooled;
            if best.as_ref().is_none_or(|(b, _)| var_h < *b) {
                best = Some((var_h, exchange.design));
            }
        }
        if let Some((_, design)) = best {
            push_distinct(&mut out, DesignKind::COptimal, design);
        }
    }
    if out.is_empty() {
        return Err(CandidateError::NoneFits(why_not.join(" | ")));
    }
    Ok(out)
}

fn push_distinct(out: &mut Vec<Candidate>, kind: DesignKind, design: Design) {
    if !out.iter().any(|c| c.design.frames == design.frames) {
        out.push(Candidate { kind, design });
    }
}

/// The chooser over `candidate_designs`: the lowest predicted pooled `var(H)`, with the
/// kind of the design it took.
pub fn choose_design(target: &HdrTarget, noise: &NoiseModel, samples: &[PixelSample], options: &CandidateOptions) -> Result<(DesignKind, Choice), CandidateError> {
    let candidates = candidate_designs(target, noise, samples, options)?;
    let designs: Vec<Design> = candidates.iter().map(|c| c.design.clone()).collect();
    let choice = choose(&designs, target, noise, samples).map_err(|source| CandidateError::Choose { kind: "chooser", source })?;
    let kind = candidates.iter().find(|c| c.design == choice.design).map_or(DesignKind::AllRegions, |c| c.kind);
    Ok((kind, choice))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(max_exposure_secs: f64, read_noise_e: f64) -> NoiseModel {
        NoiseModel { dark_current_e_per_s: 0.0, read_noise_e, electrons_per_count: 1.0, full_well_e: 20_000.0, max_exposure_secs, full_well_fill_fraction: 0.8 }
    }

    /// Four regions, two levels; each pixel sees every region alike.
    fn scene(rate_e_per_s: f64) -> (HdrTarget, Vec<PixelSample>) {
        let space = UnknownSpace::new(4, 0, 1).unwrap();
        let target = HdrTarget::new(space, &[1.0; 4]).unwrap();
        let samples = (0..8)
            .map(|p| PixelSample { component_rates_e_per_s: (0..8).map(|u| rate_e_per_s * (1.0 + 0.1 * p as f64) * if u % 2 == 1 { 0.1 } else { 1.0 }).collect(), black_rate_e_per_s: 1.0 })
            .collect();
        (target, samples)
    }

    #[test]
    fn every_candidate_fills_the_budget_and_the_choice_is_the_lowest_prediction() {
        let (target, samples) = scene(2_000.0);
        let n = noise(0.1, 30.0);
        let options = CandidateOptions::new(20, 2);
        let candidates = candidate_designs(&target, &n, &samples, &options).unwrap();
        assert!(candidates.len() >= 3, "{:?}", candidates.iter().map(|c| c.kind).collect::<Vec<_>>());
        assert!(candidates.iter().all(|c| c.design.frames.len() == 20));
        let (_, choice) = choose_design(&target, &n, &samples, &options).unwrap();
        for c in &candidates {
            let p = crate::prediction::predict(&c.design, &target, &n, &samples).unwrap();
            assert!(choice.predicted_var_h_pooled <= p.var_h_pooled * (1.0 + 1e-12), "{} predicts {} below the choice's {}", c.kind.slug(), p.var_h_pooled, choice.predicted_var_h_pooled);
        }
        // The black frames cancel the lit ones: H carries no black light.
        assert!(choice.weights.iter().sum::<f64>().abs() < 1e-9 * choice.weights.iter().map(|w| w.abs()).sum::<f64>());
    }

    #[test]
    fn read_noise_prefers_lighting_every_region_at_once() {
        let (target, samples) = scene(500.0);
        let (kind, _) = choose_design(&target, &noise(0.05, 60.0), &samples, &CandidateOptions { kinds: vec![DesignKind::AllRegions, DesignKind::OneAtATime], ..CandidateOptions::new(20, 2) }).unwrap();
        assert_eq!(kind, DesignKind::AllRegions);
    }

    #[test]
    fn an_empty_pair_needs_no_frames_and_lets_all_regions_make_h() {
        // Level 1 shows nothing in regions 0 and 1: all regions per level still makes H
        // (those pairs are known to be zero).
        let space = UnknownSpace::new(4, 0, 1).unwrap();
        let empty: Vec<bool> = (0..8).map(|u| u % 2 == 1 && u / 2 < 2).collect();
        let target = HdrTarget::new(space, &[1.0; 4]).unwrap().with_empty_unknowns(empty.clone()).unwrap();
        let samples: Vec<PixelSample> = (0..8)
            .map(|p| PixelSample { component_rates_e_per_s: (0..8).map(|u| if empty[u] { 0.0 } else { 300.0 + 10.0 * p as f64 }).collect(), black_rate_e_per_s: 1.0 })
            .collect();
        let n = noise(0.05, 60.0);
        let all = crate::design::all_regions_per_level_design(&space, 0.05).unwrap();
        let all = &frame_budget_variants(&all, 12, 2, 0.05).unwrap()[0];
        let p = crate::prediction::predict(all, &target, &n, &samples).expect("all regions makes H with empty pairs");
        assert!(p.var_h_pooled.is_finite());
        // Asking those pairs' coefficients to be 0 instead is not the same: all regions
        // per level cannot weigh one region of a frame apart from another.
        let zero_c = nalgebra::DVector::from_iterator(8, (0..8).map(|u| if empty[u] { 0.0 } else { 10f64.powi((u % 2) as i32) }));
        let strict = HdrTarget::from_coefficients(space, zero_c).unwrap();
        assert!(crate::prediction::predict(all, &strict, &n, &samples).is_err());
    }

    #[test]
    fn seed_blocks_are_the_largest_s_matrix_order_not_above_the_regions() {
        assert_eq!(seed_block_order(2), None);
        assert_eq!(seed_block_order(4), Some(3));
        assert_eq!(seed_block_order(7), Some(7));
        assert_eq!(seed_block_order(10), Some(7));
        assert_eq!(DesignKind::from_slug("seed-s-matrix"), Some(DesignKind::SeedSMatrix));
        assert_eq!(DesignKind::from_slug("best"), None);
    }

    #[test]
    fn a_budget_no_design_fits_is_an_error_naming_each_kind() {
        let (target, samples) = scene(500.0);
        let err = candidate_designs(&target, &noise(0.05, 60.0), &samples, &CandidateOptions::new(2, 2)).unwrap_err();
        assert!(matches!(&err, CandidateError::NoneFits(why) if why.contains("all_regions") && why.contains("one_at_a_time")), "{err}");
    }
}
