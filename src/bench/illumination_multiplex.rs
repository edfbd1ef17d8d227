//! The multiplexing figures (image-formation.md, Multiplexing), measured on the twin:
//! does the predicted `var(H)` of a design hold on the twin's sensor, and does the
//! chooser, ranking designs by that prediction, pick the design whose *measured*
//! `var(H)` is lowest?
//!
//! - `scene`: the rig, the regions and levels, and the components rendered once.
//! - `regimes`: read-limited, photon-limited and highlight; the true noise model.
//! - `designs`: the candidates at one frame budget (seed S-matrix, all regions per
//!   level, one at a time, unsaturated groups, c-optimal).
//! - `measure`: var(H) over repeated twin exposures, pooled over the object's pixels.
//!
//! Figures: `var_h_prediction_error` (worst |measured/predicted − 1| over every design
//! of every regime, ≤ 0.05) and `chooser_is_best` (1 when in all three regimes the
//! predictions separate the best design from the second by ≥ 20 %, the chosen design
//! has the lowest measured var(H), and in the highlight regime it is not all regions
//! per level); per regime, the separation and the chosen design's measured var(H)
//! over the lowest measured one are reported. Each design's line goes to stderr.

mod designs;
mod measure;
mod regimes;
mod scene;

use std::time::Instant;

use nalgebra::Isometry3;
use vilcap_multiplex::{choose, predict, Design};
use vilcap_twin::rig::{PreparedRig, RigRenderOptions};
use vilcap_twin::sensor::SensorModel;

use crate::bench::figure::{Bound, Figure, Kind};
use designs::{candidates, DesignKind};
use measure::{measure, Measured};
use regimes::{regime, Regime, RegimeKind};

/// Captures per design: the per-pixel variance then has `TRIALS − 1` degrees of
/// freedom, and pooled over ~10⁵ pixels its relative error is well under 1 %.
pub const TRIALS: usize = 8;
/// The run seed every exposure's seed derives from.
pub const SEED: u64 = 0x6D75_7874;
pub const VAR_H_PREDICTION_BOUND: f64 = 0.05;
/// A regime separates designs when the second-best prediction is ≥ 20 % above the best.
pub const REGIME_SEPARATION: f64 = 1.2;
/// The pool: at least this many pixels.
pub const MIN_POOLED_PIXELS: usize = 100_000;

/// One design of one regime: predicted and measured.
struct Judged {
    kind: DesignKind,
    predicted: f64,
    measured: Measured,
}

struct RegimeResult {
    kind: RegimeKind,
    chosen: DesignKind,
    judged: Vec<Judged>,
}

impl RegimeResult {
    /// Second-best over best predicted var(H) (∞ with one candidate).
    fn separation(&self) -> f64 {
        let mut p: Vec<f64> = self.judged.iter().map(|j| j.predicted).collect();
        p.sort_by(f64::total_cmp);
        if p.len() < 2 {
            f64::INFINITY
        } else {
            p[1] / p[0]
        }
    }

    /// The chosen design's measured var(H) over the lowest measured one (1 = best).
    fn chosen_over_best_measured(&self) -> f64 {
        let best = self.judged.iter().map(|j| j.measured.var_h_pooled).fold(f64::INFINITY, f64::min);
        let chosen = self.judged.iter().find(|j| j.kind == self.chosen).map_or(f64::INFINITY, |j| j.measured.var_h_pooled);
        chosen / best
    }

    fn chooser_is_best(&self) -> bool {
        let not_trivial = self.kind != RegimeKind::Highlight || self.chosen != DesignKind::AllRegions;
        self.separation() >= REGIME_SEPARATION && self.chosen_over_best_measured() <= 1.0 && not_trivial
    }
}

pub fn figures(accuracy: bool) -> Result<Vec<Figure>, String> {
    if !accuracy {
        return Ok(Vec::new());
    }
    let start = Instant::now();
    let rig = PreparedRig::new(scene::world()?).map_err(|e| e.to_string())?;
    let components = scene::render_components(&rig, &Isometry3::identity(), &RigRenderOptions::dry_run())?;
    let pooled = measure::measured_pixel_count(components.pixels.len());
    if pooled < MIN_POOLED_PIXELS {
        return Err(format!("multiplexing figures: the object covers {pooled} pixels, fewer than the {MIN_POOLED_PIXELS} they pool over"));
    }
    let sensor = SensorModel::reference();
    let mut results = Vec::new();
    for kind in RegimeKind::ALL {
        let regime = regime(kind, &components, &sensor)?;
        results.push(judge_regime(&regime, &sensor)?);
    }
    let mut out = summary_figures(&results);
    out.push(Figure::new("multiplex_pooled_pixels", pooled as f64, "pixels", Bound::AtLeast(MIN_POOLED_PIXELS as f64), Kind::Accuracy));
    out.push(Figure::new("multiplex_render_secs", components.render_secs, "s", Bound::Reported, Kind::Accuracy));
    out.push(Figure::new("multiplex_figures_secs", start.elapsed().as_secs_f64(), "s", Bound::Reported, Kind::Accuracy));
    Ok(out)
}

fn judge_regime(regime: &Regime, sensor: &SensorModel) -> Result<RegimeResult, String> {
    let slug = regime.kind.slug();
    let candidates = candidates(regime)?;
    let designs: Vec<Design> = candidates.iter().map(|c| c.design.clone()).collect();
    let choice = choose(&designs, &regime.target, &regime.noise, &regime.samples).map_err(|e| format!("{slug}: {e}"))?;
    let chosen = candidates.iter().find(|c| c.design == choice.design).map(|c| c.kind).ok_or_else(|| format!("{slug}: the chosen design is not a candidate"))?;
    let mut judged = Vec::new();
    for (i, candidate) in candidates.iter().enumerate() {
        let name = candidate.kind.slug();
        let prediction = predict(&candidate.design, &regime.target, &regime.noise, &regime.samples).map_err(|e| format!("{slug}/{name}: {e}"))?;
        let site = format!("multiplex-{slug}-{name}");
        let measured = measure(regime, &candidate.design, &prediction, sensor, TRIALS, SEED.wrapping_add(i as u64), &site)?;
        eprintln!(
            "  {slug:>15} {name:<20} var(H) predicted {:.4e} measured {:.4e} ({:+.2} %, se {:.2} %){}",
            prediction.var_h_pooled,
            measured.var_h_pooled,
            100.0 * (measured.var_h_pooled / prediction.var_h_pooled - 1.0),
            100.0 * measured.rel_standard_error,
            if candidate.kind == chosen { "  ← chosen" } else { "" }
        );
        judged.push(Judged { kind: candidate.kind, predicted: prediction.var_h_pooled, measured });
    }
    Ok(RegimeResult { kind: regime.kind, chosen, judged })
}

fn summary_figures(results: &[RegimeResult]) -> Vec<Figure> {
    let mut out = Vec::new();
    let worst = results.iter().flat_map(|r| &r.judged).map(|j| (j.measured.var_h_pooled / j.predicted - 1.0).abs()).fold(0.0, f64::max);
    out.push(Figure::new("var_h_prediction_error", worst, "ratio", Bound::AtMost(VAR_H_PREDICTION_BOUND), Kind::Accuracy));
    let all_best = results.len() == RegimeKind::ALL.len() && results.iter().all(RegimeResult::chooser_is_best);
    out.push(Figure::new("chooser_is_best", f64::from(u8::from(all_best)), "flag", Bound::AtLeast(1.0), Kind::Accuracy));
    for r in results {
        let slug = r.kind.slug();
        out.push(Figure::new(&format!("multiplex_{slug}_separation"), r.separation(), "ratio", Bound::Reported, Kind::Accuracy));
        out.push(Figure::new(&format!("multiplex_{slug}_chosen_over_best_measured"), r.chosen_over_best_measured(), "ratio", Bound::Reported, Kind::Accuracy));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn judged(kind: DesignKind, predicted: f64, measured: f64) -> Judged {
        Judged { kind, predicted, measured: Measured { var_h_pooled: measured, rel_standard_error: 0.002, saturated_photosites: 0 } }
    }

    fn result(kind: RegimeKind, chosen: DesignKind, judged: Vec<Judged>) -> RegimeResult {
        RegimeResult { kind, chosen, judged }
    }

    #[test]
    fn the_chooser_counts_as_best_only_when_separated_lowest_measured_and_not_trivial() {
        use DesignKind::*;
        let good = result(RegimeKind::ReadLimited, COptimal, vec![judged(AllRegions, 1.5, 1.49), judged(COptimal, 1.0, 1.01)]);
        assert!(good.chooser_is_best());
        assert!((good.separation() - 1.5).abs() < 1e-12);
        // Measured, another design is lower: the prediction misled the chooser.
        let misled = result(RegimeKind::ReadLimited, COptimal, vec![judged(AllRegions, 1.5, 0.99), judged(COptimal, 1.0, 1.01)]);
        assert!(!misled.chooser_is_best());
        assert!(misled.chosen_over_best_measured() > 1.0);
        // Predictions within 20 %: the regime does not tell designs apart.
        let close = result(RegimeKind::PhotonLimited, COptimal, vec![judged(AllRegions, 1.1, 1.1), judged(COptimal, 1.0, 1.0)]);
        assert!(!close.chooser_is_best());
        // The highlight regime must be one where all regions per level is not the answer.
        let trivial = result(RegimeKind::Highlight, AllRegions, vec![judged(AllRegions, 1.0, 1.0), judged(OneAtATime, 2.0, 2.0)]);
        assert!(!trivial.chooser_is_best());
    }

    #[test]
    fn the_summary_fails_when_a_prediction_is_off_by_more_than_five_percent() {
        use DesignKind::*;
        let results: Vec<RegimeResult> = RegimeKind::ALL.iter().map(|&k| result(k, COptimal, vec![judged(AllRegions, 2.0, 2.0), judged(COptimal, 1.0, 1.06)])).collect();
        let figures = summary_figures(&results);
        let error = figures.iter().find(|f| f.name == "var_h_prediction_error").expect("printed");
        assert!((error.value - 0.06).abs() < 1e-12 && !error.passes());
        assert!(figures.iter().any(|f| f.name == "chooser_is_best" && f.passes()));
    }
}
