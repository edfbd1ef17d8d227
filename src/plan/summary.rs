//! What `vilcap plan` prints: the plan's identity and totals, then one line per pose.
//! Degrees here, as in the sequence file: this is read by the person who wrote it.

use super::disk::human_bytes;
use super::types::{ChooserKind, Plan, Segment};
use std::fmt::Write;

pub fn summary(plan: &Plan) -> String {
    let t = &plan.totals;
    let adaptive = plan.segments.iter().any(|s| matches!(s, Segment::Adaptive { .. }));
    let mut out = String::new();
    // `write!` into a String cannot fail; the results are ignored for that reason.
    let _ = writeln!(out, "sequence {} ({}, {})", plan.sequence_name, plan.sequence_source, plan.sequence_sha256);
    let _ = writeln!(out, "rig {} (rig {}, calibration {})", plan.rig_name, plan.rig_sha256, plan.calibration_sha256);
    let _ = writeln!(out, "poses {}, steps {}, moves {}, frames {}", t.poses, t.steps, t.moves, t.frames);
    let bound = if adaptive { " (ETA is an upper bound for adaptive poses)" } else { "" };
    let _ = writeln!(out, "ETA {} ({:.3} s){bound}", hms(t.eta_secs), t.eta_secs);
    let raw = if plan.keep_raw_frames { "raw frames kept" } else { "raw frames not kept" };
    let _ = writeln!(out, "disk needed {} ({} bytes, {raw})", human_bytes(t.disk_bytes), t.disk_bytes);
    if let Some(m) = &plan.multiplex {
        let design = m.design.as_deref().map_or("chosen per pose by predicted var(H) from the calibration".to_string(), |d| format!("`{d}` at every pose"));
        let _ = writeln!(
            out,
            "multiplexed: {} × {} regions, {} frames per pose and camera ({} black at least), exposures up to {} s, design {design}",
            m.columns, m.rows, m.frames, m.min_black_frames, m.exposure_secs
        );
    }
    let mut next_index = 0usize;
    for (s, segment) in plan.segments.iter().enumerate() {
        match segment {
            Segment::Fixed { poses } => {
                for p in poses {
                    let _ = writeln!(
                        out,
                        "pose {:>4}  pan {:>8.3}°  tilt {:>7.3}°  start {} ({:.3} s)",
                        p.index,
                        p.view.pan_rad.to_degrees(),
                        p.view.tilt_rad.to_degrees(),
                        hms(p.start.secs_f64()),
                        p.start.secs_f64()
                    );
                    next_index = p.index + 1;
                }
            }
            Segment::Adaptive { count, candidates, chooser } => {
                let chooser = match chooser {
                    ChooserKind::FarthestFirst => "farthest-first",
                    ChooserKind::SlfQuality => "slf-quality",
                };
                let last = next_index + count.saturating_sub(1);
                let _ = writeln!(
                    out,
                    "poses {next_index}..={last}  adaptive (segment {s}): {count} of {} candidates, chosen {chooser} at run time",
                    candidates.len()
                );
                for (c, v) in candidates.iter().enumerate() {
                    let _ = writeln!(out, "  candidate {c:>3}  pan {:>8.3}°  tilt {:>7.3}°", v.pan_rad.to_degrees(), v.tilt_rad.to_degrees());
                }
                next_index += count;
            }
        }
    }
    if !plan.directions.is_empty() {
        let had = plan.directions.iter().filter(|d| !d.shots.is_empty()).count();
        let _ = writeln!(out, "directions (board frame, toward the camera): {had} of {} can be had", plan.directions.len());
        for d in &plan.directions {
            let asked = format!("segment {} direction {:>3}  azimuth {:>8.3}°  elevation {:>7.3}°", d.segment, d.direction, d.azimuth_deg, d.elevation_deg);
            for shot in &d.shots {
                let _ = writeln!(
                    out,
                    "  {asked}  {}: pan {:>8.3}°  tilt {:>7.3}°  (off by {:.2}°)  window {:.3} sr, lights {:.3} sr",
                    shot.camera, shot.pan_deg, shot.tilt_deg, shot.residual_deg, shot.window_sr, shot.lit_sr
                );
            }
            if d.shots.is_empty() {
                let why: Vec<String> = d.refused.iter().map(|(camera, reason)| format!("{camera}: {reason}")).collect();
                let _ = writeln!(out, "  {asked}  cannot be had: {}", why.join("; "));
            }
        }
    }
    out
}

/// `h:mm:ss`, rounded to the second.
pub fn hms(secs: f64) -> String {
    let total = if secs.is_finite() && secs > 0.0 { secs.round() as u64 } else { 0 };
    format!("{}:{:02}:{:02}", total / 3600, total / 60 % 60, total % 60)
}
