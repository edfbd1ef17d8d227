//! Sequence + rig → [`Plan`]: parse, check everything a person could get wrong, then
//! expand and time the poses. Nothing here touches a device.

use super::disk::disk_bytes;
use super::parse::parse_sequence;
use super::poses::{segment_views, SegmentViews};
use super::schedule::steps_per_pose;
use super::source::SequenceSource;
use super::timeline::build_timeline;
use super::types::{Pattern, Plan, PlanTotals, PoseTemplate, Segment, View, PLAN_FORMAT_VERSION};
use super::validate::{check_cameras, check_patterns, check_top};
use std::path::PathBuf;
use vilcap_scene::{ContentHash, InputError, InputErrorKind, LoadedRig};

#[derive(Debug, Clone, PartialEq)]
pub struct CompileOptions {
    /// A dry run drops raw frames unless the sequence asks to keep them.
    pub dry_run: bool,
    /// Rig `x` is `<calibration_root>/x/rig.toml`.
    pub calibration_root: PathBuf,
}

pub fn compile(seq: &SequenceSource, rig: &LoadedRig, opts: &CompileOptions) -> Result<Plan, InputError> {
    let faults = seq.faults();
    let file = parse_sequence(&seq.text, &seq.source)?;
    check_top(&file, rig, faults)?;
    let cameras = check_cameras(&file, rig, faults)?;
    let multiplex = super::multiplex::check_multiplex(&file, &cameras, rig, faults)?;
    let (multiplex, patterns) = match multiplex {
        Some((m, slots)) => (Some(m), slots),
        None => (None, check_patterns(&file, seq.folder.as_deref(), &cameras, rig, faults)?),
    };
    let probe = super::probe::check_probe(&file, seq.folder.as_deref(), &patterns, multiplex.is_some(), faults)?;
    if file.segments.is_empty() {
        return Err(faults.whole(InputErrorKind::EmptyPlan, "no [[segments]]: the plan has no poses").field("segments"));
    }
    let mut views = Vec::with_capacity(file.segments.len());
    let mut directions = Vec::new();
    for (i, entry) in file.segments.iter().enumerate() {
        let (v, outcomes) = segment_views(&entry.typed(i, faults)?, i, rig, faults)?;
        views.push(v);
        directions.extend(outcomes);
    }

    let pt = &rig.rig.pan_tilt;
    let pr = &rig.rig.projector;
    let template = PoseTemplate {
        cameras: cameras.iter().map(|(_, c)| c.name.clone()).collect(),
        settle_secs: file.settle_secs,
        speed_rad_per_sec: file.speed_deg_per_sec.to_radians(),
        accel_rad_per_sec2: file.accel_deg_per_sec2.to_radians(),
        backlash_approach_rad: pt.backlash_approach_deg.to_radians(),
        grab_timeout_secs: file.grab_timeout_secs,
        projector_latency_secs: pr.latency_frames as f64 / pr.refresh_hz,
        readout_secs: cameras.iter().map(|(_, c)| c.readout_secs).collect(),
        warmup_secs: pr.warmup_secs,
    };
    let park = View {
        pan_rad: pt.park_pan_deg.unwrap_or(0.0).to_radians(),
        tilt_rad: pt.park_tilt_deg.unwrap_or(0.0).to_radians(),
    };
    let poses: usize = views
        .iter()
        .map(|v| match v {
            SegmentViews::Fixed(vs) => vs.len(),
            SegmentViews::Adaptive { count, .. } => *count,
        })
        .sum();
    let timeline = build_timeline(&template, &patterns, park, views);
    let keep_raw_frames = file.keep_raw_frames.unwrap_or(!opts.dry_run);
    let totals = totals(&template, &timeline.segments, &patterns, poses, timeline.eta_secs, {
        let specs: Vec<_> = cameras.iter().map(|(_, c)| *c).collect();
        disk_bytes(&specs, patterns.len(), poses, keep_raw_frames)
    });
    Ok(Plan {
        format_version: PLAN_FORMAT_VERSION,
        sequence_name: file.name,
        sequence_source: seq.source.clone(),
        sequence_sha256: ContentHash::of(seq.text.as_bytes()),
        rig_name: rig.rig.name.clone(),
        rig_sha256: rig.rig_sha256.clone(),
        calibration_sha256: rig.calibration_sha256(),
        seed: file.seed,
        keep_raw_frames,
        patterns,
        template,
        segments: timeline.segments,
        totals,
        probe,
        multiplex,
        directions,
    })
}

fn totals(template: &PoseTemplate, segments: &[Segment], patterns: &[Pattern], poses: usize, eta_secs: f64, disk_bytes: u64) -> PlanTotals {
    // Adaptive poses are not expanded yet; they will have the template's step count.
    let per_pose = steps_per_pose(template, patterns);
    let steps = segments
        .iter()
        .map(|s| match s {
            Segment::Fixed { poses } => poses.iter().map(|p| p.steps.len()).sum(),
            Segment::Adaptive { count, .. } => count * per_pose,
        })
        .sum();
    PlanTotals { poses, steps, moves: 2 * poses, frames: poses * template.cameras.len() * patterns.len(), eta_secs, disk_bytes }
}
