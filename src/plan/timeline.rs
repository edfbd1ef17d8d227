//! Pose start times and the ETA. Fixed poses are exact; an adaptive pose's view is
//! chosen at run time, so it is charged the worst approach it could need — from any
//! place the unit might be to any candidate — which makes the ETA, and the start of
//! any fixed pose after an adaptive segment, an upper bound.

use super::poses::SegmentViews;
use super::schedule::{approach_secs, expand_pose, pose_body_secs};
use super::types::{Pattern, PoseTemplate, Segment, View};
use vilcap_api::ClockTime;

/// Segments with their fixed poses expanded and timed, and when the last checkpoint ends.
pub struct Timeline {
    pub segments: Vec<Segment>,
    pub eta_secs: f64,
}

pub fn build_timeline(template: &PoseTemplate, patterns: &[Pattern], park: View, views: Vec<SegmentViews>) -> Timeline {
    // The places the unit may be after the previous pose's checkpoint.
    let mut from: Vec<View> = vec![park];
    // Time the previous pose's checkpoint ends (the projector's warm-up before the
    // first pose).
    let mut cursor = ClockTime::ZERO.plus_secs(template.warmup_secs);
    let mut index = 0usize;
    let mut segments = Vec::with_capacity(views.len());
    for seg in views {
        match seg {
            SegmentViews::Fixed(vs) => {
                let mut poses = Vec::with_capacity(vs.len());
                for view in vs {
                    let approach = worst(from.iter().map(|&f| approach_secs(template, f, view)));
                    let start = cursor.plus_secs(approach);
                    cursor = start.plus_secs(pose_body_secs(template, patterns, view));
                    poses.push(expand_pose(template, patterns, index, view, start));
                    from = vec![view];
                    index += 1;
                }
                segments.push(Segment::Fixed { poses });
            }
            SegmentViews::Adaptive { count, candidates, chooser } => {
                let body = worst(candidates.iter().map(|&c| pose_body_secs(template, patterns, c)));
                for _ in 0..count {
                    let approach = worst(from.iter().flat_map(|&f| candidates.iter().map(move |&c| (f, c))).map(|(f, c)| approach_secs(template, f, c)));
                    cursor = cursor.plus_secs(approach).plus_secs(body);
                    from = candidates.clone();
                }
                index += count;
                segments.push(Segment::Adaptive { count, candidates, chooser });
            }
        }
    }
    Timeline { segments, eta_secs: cursor.secs_f64() }
}

fn worst(secs: impl Iterator<Item = f64>) -> f64 {
    secs.fold(0.0, f64::max)
}
