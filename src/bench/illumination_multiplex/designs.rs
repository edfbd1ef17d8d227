//! The candidate designs of a regime, each at the same frame budget (black frames
//! counted in it): the seed's S-matrix scheme, all regions per level, one at a time,
//! all regions per level in groups that do not saturate, and the c-optimal design
//! found by coordinate exchange from the best of them.

use vilcap_multiplex::{
    all_regions_per_level_design, c_optimal_design, choose, frame_budget_variants, one_at_a_time_design, seed_s_matrix_design, unsaturated_region_groups, Design,
    DesignFrame, ExchangeOptions, PixelSample, UnknownSpace,
};

use super::regimes::Regime;

/// Frames per pose, black frames included (two per unknown).
pub const FRAME_BUDGET: usize = 28;
pub const MIN_BLACK_FRAMES: usize = 1;
/// The seed's S-matrix order: one block over the seven regions.
pub const S_MATRIX_ORDER: usize = 7;
/// Pixels the exchange predicts over (a stride of the pool, plus the brightest pixel
/// of every unknown so its saturation cuts are the pool's): every evaluation is a
/// prediction, and the pool's 10⁵ pixels would make the search take minutes.
pub const EXCHANGE_SAMPLES: usize = 800;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignKind {
    AllRegions,
    SeedSMatrix,
    OneAtATime,
    UnsaturatedGroups,
    COptimal,
}

impl DesignKind {
    pub fn slug(self) -> &'static str {
        match self {
            DesignKind::AllRegions => "all_regions",
            DesignKind::SeedSMatrix => "seed_s_matrix",
            DesignKind::OneAtATime => "one_at_a_time",
            DesignKind::UnsaturatedGroups => "unsaturated_groups",
            DesignKind::COptimal => "c_optimal",
        }
    }
}

pub struct Candidate {
    pub kind: DesignKind,
    pub design: Design,
}

/// A stride of the samples plus each unknown's brightest.
fn exchange_samples(samples: &[PixelSample]) -> Vec<PixelSample> {
    let stride = samples.len().div_ceil(EXCHANGE_SAMPLES).max(1);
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

/// All regions per level, each level's regions in the groups that light together
/// at the longest exposure without the saturation cut (`unsaturated_region_groups` on
/// that level alone: a highlight at the top level splits the top level only).
fn unsaturated_groups_design(regime: &Regime, exposure_secs: f64) -> Result<Design, String> {
    let space = *regime.target.space();
    let mut frames = Vec::new();
    for level in space.levels() {
        let level_space = UnknownSpace::new(space.region_count(), level, level).map_err(|e| e.to_string())?;
        let level_samples: Vec<PixelSample> = regime
            .samples
            .iter()
            .map(|s| PixelSample {
                component_rates_e_per_s: (0..space.region_count()).map(|region| space.index(region, level).map_or(0.0, |u| s.component_rates_e_per_s[u])).collect(),
                black_rate_e_per_s: s.black_rate_e_per_s,
            })
            .collect();
        for group in unsaturated_region_groups(&level_space, &regime.noise, &level_samples).map_err(|e| e.to_string())? {
            let mut level_of_region = vec![None; space.region_count()];
            for region in group {
                level_of_region[region] = Some(level);
            }
            frames.push(DesignFrame { level_of_region, exposure_secs });
        }
    }
    Ok(Design { name: "all regions per level in unsaturated groups".into(), frames })
}

/// The best budget split of each structured design, then the c-optimal one. A
/// candidate identical in its frames to an earlier one is left out (in a regime
/// without a highlight the unsaturated groups are all regions in one group).
pub fn candidates(regime: &Regime) -> Result<Vec<Candidate>, String> {
    let space = *regime.target.space();
    let exposure_secs = regime.noise.max_exposure_secs;
    let units = [
        (DesignKind::AllRegions, all_regions_per_level_design(&space, exposure_secs).map_err(|e| e.to_string())),
        (DesignKind::SeedSMatrix, seed_s_matrix_design(&space, S_MATRIX_ORDER, exposure_secs).map_err(|e| e.to_string())),
        (DesignKind::OneAtATime, one_at_a_time_design(&space, exposure_secs).map_err(|e| e.to_string())),
        (DesignKind::UnsaturatedGroups, unsaturated_groups_design(regime, exposure_secs)),
    ];
    let mut out: Vec<Candidate> = Vec::new();
    for (kind, unit) in units {
        let unit = unit.map_err(|e| format!("{}: {e}", kind.slug()))?;
        let variants = frame_budget_variants(&unit, FRAME_BUDGET, MIN_BLACK_FRAMES, exposure_secs).map_err(|e| format!("{}: {e}", kind.slug()))?;
        let best = choose(&variants, &regime.target, &regime.noise, &regime.samples).map_err(|e| format!("{}: {e}", kind.slug()))?;
        push_distinct(&mut out, kind, best.design);
    }
    // Coordinate exchange ends in a local optimum that depends on its start (splitting
    // a region off a level takes two moves, each useless alone), so it starts from
    // every structured candidate and the best result is the c-optimal design.
    let search_samples = exchange_samples(&regime.samples);
    let mut best: Option<(f64, Design)> = None;
    for start in &out {
        let exchange = c_optimal_design(&start.design, &regime.target, &regime.noise, &search_samples, ExchangeOptions::default()).map_err(|e| format!("c-optimal from {}: {e}", start.kind.slug()))?;
        let var_h = exchange.prediction.var_h_pooled;
        if best.as_ref().is_none_or(|(b, _)| var_h < *b) {
            best = Some((var_h, exchange.design));
        }
    }
    let (_, design) = best.ok_or("no structured design to start the exchange from")?;
    push_distinct(&mut out, DesignKind::COptimal, design);
    Ok(out)
}

fn push_distinct(out: &mut Vec<Candidate>, kind: DesignKind, design: Design) {
    if !out.iter().any(|c| c.design.frames == design.frames) {
        out.push(Candidate { kind, design });
    }
}
