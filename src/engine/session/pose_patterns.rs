//! What a pose actually shows: each probe pattern composed once for the pose's view,
//! the probe levels with nothing to show there left out, and the weights the remaining
//! frames enter `H` with.
//!
//! A probe level whose frame is black at this view (the window holds nothing of the
//! probe at that level: no sun in it, say) would only measure the projector's black
//! light and the dark signal, which the black frames measure anyway. It is not
//! captured. Its weight was cancelled by the black frames' (Σw = 0, plan/probe.rs), so
//! the black frames' weights are scaled by the share of lit weight that remains: the
//! expectation of `H` is unchanged and its variance drops.

use super::*;
use super::steps::StepError;
use std::collections::BTreeSet;

/// A pose's patterns as this view needs them.
pub(super) struct PosePatterns {
    /// Probe patterns' frames for this view (composed once, shown per camera).
    composed: BTreeMap<usize, Arc<[f32]>>,
    /// Patterns not captured at this view: probe levels whose frame is black.
    pub skipped: BTreeSet<usize>,
    /// The weight each pattern's frames enter `H` with, by pattern index.
    pub weights: Vec<f64>,
    /// A multiplexed pose's exposure per frame slot, by pattern index (`None`: the
    /// plan's).
    pub exposures_secs: Vec<Option<f64>>,
    /// A multiplexed pose's design (pose_design.rs).
    pub design: Option<super::pose_design::PoseDesign>,
}

impl PosePatterns {
    pub fn composed(&self, pattern: usize) -> Option<Arc<[f32]>> {
        self.composed.get(&pattern).cloned()
    }
}

/// A black frame: no probe, no image, drive 0, and a weight (it cancels black light).
fn is_black(p: &crate::plan::Pattern) -> bool {
    p.probe_level.is_none() && p.image_file.is_none() && p.drive_rgb == [0.0; 3] && p.weight != 0.0
}

/// The weights once `skipped` are left out: lit patterns keep theirs, black ones are
/// scaled by `Σ kept lit w / Σ lit w`, so `Σ w` stays what it was (0 with a probe).
pub(super) fn weights_without(patterns: &[crate::plan::Pattern], skipped: &BTreeSet<usize>) -> Vec<f64> {
    let lit = |i: &usize| !is_black(&patterns[*i]);
    let lit_total: f64 = (0..patterns.len()).filter(lit).map(|i| patterns[i].weight).sum();
    let lit_kept: f64 = (0..patterns.len()).filter(lit).filter(|i| !skipped.contains(i)).map(|i| patterns[i].weight).sum();
    let black_scale = if skipped.is_empty() || lit_total == 0.0 { 1.0 } else { lit_kept / lit_total };
    patterns
        .iter()
        .enumerate()
        .map(|(i, p)| match (skipped.contains(&i), is_black(p)) {
            (true, _) => 0.0,
            (false, true) => p.weight * black_scale,
            (false, false) => p.weight,
        })
        .collect()
}

/// Un-skip patterns until every shown frame's code differs from the one shown before
/// it in the low `bits` the projector shows (a late frame must never read as the next
/// pattern's). `shows` are the pose's `(pattern, frame_code)` in order; the show before
/// the pose is taken as the plan's (first code − 1).
pub(super) fn keep_codes_distinct(shows: &[(usize, u64)], skipped: &mut BTreeSet<usize>, bits: u32) {
    let mask = if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 };
    loop {
        let mut previous = shows.first().map(|(_, c)| c.wrapping_sub(1));
        let mut last_skipped: Option<usize> = None;
        let mut collision = None;
        for (pattern, code) in shows {
            if skipped.contains(pattern) {
                last_skipped = Some(*pattern);
                continue;
            }
            if previous.is_some_and(|p| p & mask == code & mask) {
                collision = last_skipped;
                break;
            }
            previous = Some(*code);
            last_skipped = None;
        }
        match collision {
            Some(p) => {
                skipped.remove(&p);
            }
            None => return,
        }
    }
}

impl Session {
    /// Compose the pose's probe patterns for its view and decide what is not captured.
    pub(super) fn pose_patterns(&self, rig: &ActiveRig, pose: &PlannedPose) -> Result<PosePatterns, StepError> {
        let resolution = rig.projector.resolution();
        let lamp_reference = self.lamp_reference_pattern();
        let mut composed = BTreeMap::new();
        let mut skipped = BTreeSet::new();
        let design = match &self.plan.multiplex {
            Some(m) => Some(self.pose_design(m, pose.view)?),
            None => None,
        };
        for (i, p) in self.plan.patterns.iter().enumerate() {
            let frame = match (&design, p.multiplex_frame, p.probe_level) {
                // A design's black frame is the plan's drive-0 frame.
                (Some(d), Some(j), _) if d.is_black(j) => continue,
                (Some(d), Some(j), _) => self.compose_slot(&d.levels[j], resolution, pose.view)?,
                (_, _, Some(_)) => self.compose_probe(i, resolution, pose.view)?,
                _ => continue,
            };
            // The lamp's reference frame is grabbed whatever it shows: its witness card
            // tracks the lamp. A design's frames are all taken: it was chosen knowing
            // which pairs are empty, and its weights count on every frame.
            if Some(i) != lamp_reference && design.is_none() && frame.iter().all(|v| *v == 0.0) {
                skipped.insert(i);
            }
            composed.insert(i, frame);
        }
        if let Ok(Some(sync)) = &self.sync {
            let shows: Vec<(usize, u64)> = pose
                .steps
                .iter()
                .filter_map(|s| match s {
                    Step::ShowPattern { pattern, frame_code } => Some((*pattern, *frame_code)),
                    _ => None,
                })
                .collect();
            keep_codes_distinct(&shows, &mut skipped, sync.layout.bits);
        }
        let slots: Vec<Option<usize>> = self.plan.patterns.iter().map(|p| p.multiplex_frame).collect();
        let (weights, exposures_secs) = match &design {
            // Nothing of a design is skipped: its own weights, black frames included.
            Some(d) => (slots.iter().map(|s| s.map_or(0.0, |j| d.weights[j])).collect(), slots.iter().map(|s| s.map(|j| d.exposures_secs[j])).collect()),
            None => (weights_without(&self.plan.patterns, &skipped), vec![None; slots.len()]),
        };
        Ok(PosePatterns { composed, skipped, weights, exposures_secs, design })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Pattern;

    fn pattern(name: &str, probe_level: Option<i32>, drive: f32, weight: f64) -> Pattern {
        Pattern {
            name: name.into(),
            drive_rgb: [drive; 3],
            image_file: None,
            exposure_secs: 0.1,
            gain_db: 0.0,
            weight,
            probe_level,
            multiplex_frame: None,
        }
    }

    /// The demo's patterns: levels −1, 0, 1 and two black frames cancelling them.
    fn demo() -> Vec<Pattern> {
        vec![
            pattern("level -1", Some(-1), 1.0, 0.1),
            pattern("level 0", Some(0), 1.0, 1.0),
            pattern("level 1", Some(1), 1.0, 10.0),
            pattern("black 1", None, 0.0, -5.55),
            pattern("black 2", None, 0.0, -5.55),
        ]
    }

    #[test]
    fn nothing_skipped_keeps_the_plan_weights() {
        let w = weights_without(&demo(), &BTreeSet::new());
        assert_eq!(w, vec![0.1, 1.0, 10.0, -5.55, -5.55]);
    }

    #[test]
    fn a_skipped_level_scales_the_black_weights_so_they_still_cancel() {
        let w = weights_without(&demo(), &BTreeSet::from([2]));
        assert_eq!(w[2], 0.0);
        assert_eq!((w[0], w[1]), (0.1, 1.0));
        assert!((w[3] + w[4] + 1.1).abs() < 1e-12, "black weights {:?} must cancel the kept 1.1", &w[3..]);
        assert!((w[3] - w[4]).abs() < 1e-15, "both black frames keep their share");
        assert!(w.iter().sum::<f64>().abs() < 1e-12);
    }

    #[test]
    fn every_level_skipped_leaves_black_frames_at_weight_zero() {
        let w = weights_without(&demo(), &BTreeSet::from([0, 1, 2]));
        assert!(w.iter().all(|w| *w == 0.0), "{w:?}");
    }

    #[test]
    fn codes_stay_distinct_in_the_bits_the_projector_shows() {
        // Codes 10..=14; with one bit, skipping 11 would put 10 and 12 side by side.
        let shows: Vec<(usize, u64)> = (0..5).map(|p| (p, 10 + p as u64)).collect();
        let mut skipped = BTreeSet::from([1]);
        keep_codes_distinct(&shows, &mut skipped, 1);
        assert!(skipped.is_empty(), "one bit: 10 then 12 read alike");
        let mut skipped = BTreeSet::from([1]);
        keep_codes_distinct(&shows, &mut skipped, 2);
        assert_eq!(skipped, BTreeSet::from([1]), "two bits tell 10 from 12");
        // Two bits, three in a row skipped: 10 then 14 read alike, so one comes back.
        let mut skipped = BTreeSet::from([1, 2, 3]);
        keep_codes_distinct(&shows, &mut skipped, 2);
        assert_eq!(skipped, BTreeSet::from([1, 2]));
    }

    #[test]
    fn a_skipped_first_show_is_checked_against_the_show_before_the_pose() {
        // The show before is code 9; with one bit, skipping pattern 0 (code 10) puts 9
        // and 11 side by side.
        let shows: Vec<(usize, u64)> = (0..3).map(|p| (p, 10 + p as u64)).collect();
        let mut skipped = BTreeSet::from([0]);
        keep_codes_distinct(&shows, &mut skipped, 1);
        assert!(skipped.is_empty());
    }
}
