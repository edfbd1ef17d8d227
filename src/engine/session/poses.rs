//! Which pose comes next: fixed from the plan, or an adaptive one chosen now (or
//! replayed from the journal), with its planned start time.

use super::*;

impl Session {
    /// The pose at `index`: fixed from the plan, or an adaptive one chosen now (or
    /// replayed from the journal).
    pub(super) fn pose_for(&mut self, index: usize) -> Flow<PlannedPose> {
        let mut base = 0usize;
        for segment in &self.plan.segments {
            match segment {
                Segment::Fixed { poses } => {
                    if let Some(p) = poses.iter().find(|p| p.index == index) {
                        return Ok(p.clone());
                    }
                    base += poses.len();
                }
                Segment::Adaptive { count, candidates, chooser } => {
                    if index < base + count {
                        let choice = match self.p.choices.get(&index) {
                            Some(c) => c.clone(),
                            None => {
                                let used: Vec<usize> = (base..index)
                                    .filter_map(|i| self.p.choices.get(&i).map(|c| c.candidate_index))
                                    .collect();
                                let captured: Vec<View> = (0..index).filter_map(|i| self.view_of(i)).collect();
                                let scores = match (chooser, self.pose_sink.as_mut()) {
                                    (crate::plan::ChooserKind::SlfQuality, Some(sink)) => sink.view_scores(candidates),
                                    _ => None,
                                };
                                let pick = choose(*chooser, candidates, &used, &captured, scores.as_deref())
                                    .ok_or_else(|| EngineError::Internal(format!("no candidate left for pose {index}")))?;
                                let view = candidates[pick];
                                let (prev_view, prev_start) = self.previous_pose(index).unwrap_or((
                                    self.park_view(),
                                    ClockTime::ZERO,
                                ));
                                let prev_end = if index == 0 {
                                    ClockTime::ZERO
                                } else {
                                    prev_start.plus_secs(pose_body_secs(&self.plan.template, &self.plan.patterns, prev_view))
                                };
                                let start = prev_end.plus_secs(approach_secs(&self.plan.template, prev_view, view));
                                let c = ChoiceDoc { pose_index: index, candidate_index: pick, view, planned_start: start };
                                self.append(vec![Document::Choice(c.clone())])?;
                                self.p.choices.insert(index, c.clone());
                                c
                            }
                        };
                        return Ok(expand_pose(&self.plan.template, &self.plan.patterns, index, choice.view, choice.planned_start));
                    }
                    base += count;
                }
            }
        }
        Err(EngineError::Internal(format!("pose {index} is not in the plan")))
    }

    pub(super) fn view_of(&self, index: usize) -> Option<View> {
        self.pose_view_and_start(index).map(|(v, _)| v)
    }

    pub(super) fn previous_pose(&self, index: usize) -> Option<(View, ClockTime)> {
        index.checked_sub(1).and_then(|i| self.pose_view_and_start(i))
    }

    pub(super) fn pose_view_and_start(&self, index: usize) -> Option<(View, ClockTime)> {
        for segment in &self.plan.segments {
            if let Segment::Fixed { poses } = segment {
                if let Some(p) = poses.iter().find(|p| p.index == index) {
                    return Some((p.view, p.start));
                }
            }
        }
        self.p.choices.get(&index).map(|c| (c.view, c.planned_start))
    }

    pub(super) fn park_view(&self) -> View {
        let pt = &self.rig.pan_tilt;
        View {
            pan_rad: pt.park_pan_deg.unwrap_or(0.0).to_radians(),
            tilt_rad: pt.park_tilt_deg.unwrap_or(0.0).to_radians(),
        }
    }
}
