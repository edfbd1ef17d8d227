//! Choosing the next view of an adaptive segment at run time. The choice is journaled
//! before the pose runs, so a resume replays it instead of choosing again.

use crate::plan::{ChooserKind, View};

fn direction(v: &View) -> [f64; 3] {
    let (sp, cp) = v.pan_rad.sin_cos();
    let (st, ct) = v.tilt_rad.sin_cos();
    [ct * cp, ct * sp, st]
}

/// Angle between the board directions of two views.
pub fn view_angle_rad(a: &View, b: &View) -> f64 {
    let (da, db) = (direction(a), direction(b));
    (da[0] * db[0] + da[1] * db[1] + da[2] * db[2]).clamp(-1.0, 1.0).acos()
}

/// The index of the next candidate, or `None` when all are used. `scores` (one per
/// candidate, from the run's SLF) decide for `SlfQuality`; without them it chooses
/// farthest-first.
pub fn choose(kind: ChooserKind, candidates: &[View], used: &[usize], captured: &[View], scores: Option<&[f64]>) -> Option<usize> {
    match (kind, scores) {
        (ChooserKind::SlfQuality, Some(scores)) if scores.len() == candidates.len() => {
            let mut best: Option<(usize, f64)> = None;
            for (i, s) in scores.iter().enumerate() {
                // Strictly greater: ties (and NaN) go to the lower index.
                if !used.contains(&i) && best.is_none_or(|(_, b)| *s > b) {
                    best = Some((i, *s));
                }
            }
            best.map(|(i, _)| i)
        }
        (ChooserKind::FarthestFirst | ChooserKind::SlfQuality, _) => {
            let mut best: Option<(usize, f64)> = None;
            for (i, c) in candidates.iter().enumerate() {
                if used.contains(&i) {
                    continue;
                }
                let d = captured.iter().map(|v| view_angle_rad(c, v)).fold(f64::INFINITY, f64::min);
                // Strictly greater: ties go to the lower index.
                if best.is_none_or(|(_, bd)| d > bd) {
                    best = Some((i, d));
                }
            }
            best.map(|(i, _)| i)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn farthest_first_takes_the_candidate_farthest_from_everything_captured() {
        let v = |p: f64, t: f64| View { pan_rad: p.to_radians(), tilt_rad: t.to_radians() };
        let candidates = [v(10.0, 0.0), v(170.0, 0.0), v(90.0, 0.0)];
        let captured = [v(0.0, 0.0)];
        assert_eq!(choose(ChooserKind::FarthestFirst, &candidates, &[], &captured, None), Some(1));
        assert_eq!(choose(ChooserKind::FarthestFirst, &candidates, &[1], &captured, None), Some(2));
        assert_eq!(choose(ChooserKind::FarthestFirst, &candidates, &[0, 1, 2], &captured, None), None);
    }

    #[test]
    fn slf_quality_takes_the_best_scored_unused_candidate_and_falls_back_without_scores() {
        let v = |p: f64, t: f64| View { pan_rad: p.to_radians(), tilt_rad: t.to_radians() };
        let candidates = [v(10.0, 0.0), v(170.0, 0.0), v(90.0, 0.0)];
        let captured = [v(0.0, 0.0)];
        let scores = [5.0, 1.0, 9.0];
        assert_eq!(choose(ChooserKind::SlfQuality, &candidates, &[], &captured, Some(&scores)), Some(2));
        assert_eq!(choose(ChooserKind::SlfQuality, &candidates, &[2], &captured, Some(&scores)), Some(0));
        assert_eq!(choose(ChooserKind::SlfQuality, &candidates, &[0, 2], &captured, Some(&scores)), Some(1));
        assert_eq!(choose(ChooserKind::SlfQuality, &candidates, &[], &captured, None), Some(1), "farthest-first without an SLF");
        assert_eq!(choose(ChooserKind::SlfQuality, &candidates, &[], &captured, Some(&[1.0])), Some(1), "scores of the wrong length are not used");
    }
}
