//! Segments → views, refusing any pose (or its backlash approach point) beyond the
//! rig's pan/tilt limits. Degrees in, radians out.

use super::directions::{plan_directions, DirectionOutcome};
use super::fault::Faults;
use super::sequence::{ChooserEntry, SegmentSpec};
use super::types::{ChooserKind, View};
use vilcap_scene::{InputError, InputErrorKind, LoadedRig};

/// More poses than this is a typo (a step of 0.0001°), not a capture.
pub const MAX_POSES_PER_SEGMENT: usize = 100_000;

#[derive(Debug, Clone, PartialEq)]
pub enum SegmentViews {
    Fixed(Vec<View>),
    Adaptive { count: usize, candidates: Vec<View>, chooser: ChooserKind },
}

/// The segment's views; a `directions` segment's are planned, and what became of each
/// direction comes with them (empty for the other kinds).
pub fn segment_views(spec: &SegmentSpec, index: usize, rig: &LoadedRig, faults: Faults) -> Result<(SegmentViews, Vec<DirectionOutcome>), InputError> {
    if let SegmentSpec::Directions { directions_deg } = spec {
        let (views, outcomes) = plan_directions(directions_deg, index, rig, faults)?;
        return Ok((SegmentViews::Fixed(views), outcomes));
    }
    pan_tilt_views(spec, index, rig, faults).map(|v| (v, Vec::new()))
}

fn pan_tilt_views(spec: &SegmentSpec, index: usize, rig: &LoadedRig, faults: Faults) -> Result<SegmentViews, InputError> {
    let fault = |kind, key: &str, reason: String| faults.entry(kind, "segments", index, key, reason);
    match spec {
        SegmentSpec::Grid { pan_start_deg, pan_stop_deg, pan_step_deg, tilt_deg } => {
            for (key, v) in [("pan_start_deg", pan_start_deg), ("pan_stop_deg", pan_stop_deg), ("pan_step_deg", pan_step_deg)] {
                if !v.is_finite() {
                    return Err(fault(InputErrorKind::InvalidValue, key, format!("{v} is not a finite angle")));
                }
            }
            if *pan_step_deg <= 0.0 {
                return Err(fault(InputErrorKind::Contradiction, "pan_step_deg", format!("step {pan_step_deg}° must be positive")));
            }
            if pan_start_deg > pan_stop_deg {
                let reason = format!("start {pan_start_deg}° is past stop {pan_stop_deg}°; the grid pans upward from start to stop");
                return Err(fault(InputErrorKind::Contradiction, "pan_stop_deg", reason));
            }
            if tilt_deg.is_empty() {
                return Err(fault(InputErrorKind::EmptyPlan, "tilt_deg", "no tilts: the grid has no poses".into()));
            }
            // A small tolerance so that a stop a whole number of steps away is included
            // despite rounding (-90 + 4 × 45 must give 90).
            let pans_f = ((pan_stop_deg - pan_start_deg) / pan_step_deg + 1e-9).floor() + 1.0;
            if pans_f * tilt_deg.len() as f64 > MAX_POSES_PER_SEGMENT as f64 {
                let reason = format!("the grid has {} poses, more than {MAX_POSES_PER_SEGMENT}", pans_f * tilt_deg.len() as f64);
                return Err(fault(InputErrorKind::InvalidValue, "pan_step_deg", reason));
            }
            let pans = pans_f as usize;
            let mut views = Vec::with_capacity(pans * tilt_deg.len());
            for &tilt in tilt_deg {
                for k in 0..pans {
                    let pan = pan_start_deg + k as f64 * pan_step_deg;
                    let pan_key = if pan > rig.rig.pan_tilt.pan_max_deg { "pan_stop_deg" } else { "pan_start_deg" };
                    check_view(pan, tilt, rig, |kind, axis, r| fault(kind, if axis == "pan" { pan_key } else { "tilt_deg" }, r))?;
                    views.push(to_view(pan, tilt));
                }
            }
            Ok(SegmentViews::Fixed(views))
        }
        SegmentSpec::Views { views_deg } => {
            if views_deg.is_empty() {
                return Err(fault(InputErrorKind::EmptyPlan, "views_deg", "no views: the segment has no poses".into()));
            }
            Ok(SegmentViews::Fixed(checked_views(views_deg, rig, |kind, r| fault(kind, "views_deg", r))?))
        }
        SegmentSpec::Adaptive { count, chooser, views_deg } => {
            if views_deg.is_empty() {
                return Err(fault(InputErrorKind::EmptyPlan, "views_deg", "no candidate views".into()));
            }
            if *count == 0 {
                return Err(fault(InputErrorKind::EmptyPlan, "count", "count 0: the segment has no poses".into()));
            }
            if *count > views_deg.len() {
                let reason = format!("count {count} is more than the {} candidate views", views_deg.len());
                return Err(fault(InputErrorKind::Contradiction, "count", reason));
            }
            let candidates = checked_views(views_deg, rig, |kind, r| fault(kind, "views_deg", r))?;
            let chooser = match chooser {
                ChooserEntry::FarthestFirst => ChooserKind::FarthestFirst,
                ChooserEntry::SlfQuality => ChooserKind::SlfQuality,
            };
            Ok(SegmentViews::Adaptive { count: *count, candidates, chooser })
        }
        SegmentSpec::Directions { .. } => Err(fault(InputErrorKind::Contradiction, "kind", "a directions segment is planned, not read as pan/tilt views".into())),
    }
}

fn checked_views(views_deg: &[[f64; 2]], rig: &LoadedRig, fault: impl Fn(InputErrorKind, String) -> InputError) -> Result<Vec<View>, InputError> {
    views_deg
        .iter()
        .enumerate()
        .map(|(i, &[pan, tilt])| {
            check_view(pan, tilt, rig, |kind, _, r| fault(kind, format!("view {i}: {r}")))?;
            Ok(to_view(pan, tilt))
        })
        .collect()
}

/// A pose and its approach point (below it by the backlash in both axes) must both be
/// inside the limits: the approach is a real move too.
pub(super) fn check_view(pan_deg: f64, tilt_deg: f64, rig: &LoadedRig, fault: impl Fn(InputErrorKind, &str, String) -> InputError) -> Result<(), InputError> {
    let pt = &rig.rig.pan_tilt;
    let b = pt.backlash_approach_deg;
    let name = &rig.rig.name;
    for (axis, v) in [("pan", pan_deg), ("tilt", tilt_deg)] {
        if !v.is_finite() {
            return Err(fault(InputErrorKind::InvalidValue, axis, format!("{axis} {v} is not a finite angle")));
        }
    }
    for (axis, v, min, max) in [("pan", pan_deg, pt.pan_min_deg, pt.pan_max_deg), ("tilt", tilt_deg, pt.tilt_min_deg, pt.tilt_max_deg)] {
        if v > max {
            let reason = format!("{axis} {v}° is above the limit {max}° (pan_tilt.{axis}_max_deg of rig `{name}`)");
            return Err(fault(InputErrorKind::Limit, axis, reason));
        }
        if v - b < min {
            let reason = format!(
                "{axis} {v}° has its approach point at {}° (backlash_approach_deg {b}° below), beyond the limit {min}° (pan_tilt.{axis}_min_deg of rig `{name}`)",
                v - b
            );
            return Err(fault(InputErrorKind::Limit, axis, reason));
        }
    }
    Ok(())
}

fn to_view(pan_deg: f64, tilt_deg: f64) -> View {
    View { pan_rad: pan_deg.to_radians(), tilt_rad: tilt_deg.to_radians() }
}
