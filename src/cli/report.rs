//! `vilcap report RUN`: what a run did, from its journal: steps, frames, timings and
//! errors, as text, and optionally as PNG bar charts.

use crate::cli::args::ReportArgs;
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use vilcap::records::{read_journal, read_manifest, Document, EventData, RunDir};

struct PoseRow {
    index: usize,
    frames: usize,
    saturated: u64,
    clock_end_secs: f64,
    planned_end_secs: f64,
    mean_value: f64,
    /// What `H` was divided by for the lamp (engine/lamp.rs), where it was.
    lamp_factor: Option<f64>,
}

pub fn run(args: &ReportArgs) -> Result<ExitCode> {
    let run = RunDir::open(&args.run)?;
    let journal = read_journal(&run.journal_path())?;
    let docs = journal.committed();
    let manifest = read_manifest(&run).ok();
    let mut rows: BTreeMap<usize, PoseRow> = BTreeMap::new();
    let mut problems = Vec::new();
    let mut interruptions_per_pose: BTreeMap<usize, f64> = BTreeMap::new();
    let mut planned = (0usize, 0usize, 0usize);
    let mut latencies = Vec::new();
    // Planned frames of probe levels that had nothing to show at their pose.
    let mut not_captured = 0usize;
    // A multiplexed run's designs: (pose, camera, the design's record).
    let mut designs = Vec::new();
    for doc in docs {
        match doc {
            Document::Start(s) => planned = (s.planned_poses, s.planned_steps, s.planned_frames),
            Document::Event(e) => {
                let row = rows.entry(e.pose_index).or_insert(PoseRow {
                    index: e.pose_index,
                    frames: 0,
                    saturated: 0,
                    clock_end_secs: 0.0,
                    planned_end_secs: 0.0,
                    mean_value: 0.0,
                    lamp_factor: None,
                });
                match &e.data {
                    EventData::Frame { saturated_pixels, .. } => {
                        row.frames += 1;
                        row.saturated += saturated_pixels;
                    }
                    EventData::PoseResult { camera, mean_value, lamp_factor, skipped_patterns, multiplex, .. } => {
                        not_captured += skipped_patterns.len();
                        if let Some(d) = multiplex {
                            designs.push((e.pose_index, camera.clone(), d.clone()));
                        }
                        row.mean_value = *mean_value;
                        row.lamp_factor = *lamp_factor;
                        row.clock_end_secs = e.timestamps.clock.secs_f64();
                    }
                    EventData::RejectedFrame { camera, pattern, verdict, expected_code, seen_code, min_contrast, .. } => problems.push(format!(
                        "pose {}: {camera}'s frame of pattern {pattern} rejected ({verdict}: code {seen_code} for {expected_code}, weakest bit {min_contrast:.2}), grabbed again",
                        e.pose_index
                    )),
                }
            }
            Document::Checkpoint(c) => {
                if let Some(row) = rows.get_mut(&c.pose_index) {
                    row.planned_end_secs = c.planned_end.secs_f64();
                }
            }
            Document::Interruption(i) => {
                if let Some(p) = i.pose_index {
                    *interruptions_per_pose.entry(p).or_insert(0.0) += 1.0;
                }
                problems.push(format!("{:?} at pose {:?}: {}", i.what, i.pose_index, i.reason))
            }
            Document::Stop(s) => problems.push(format!("session ended {:?}: {}", s.exit_status, s.reason)),
            Document::Latency(l) => latencies.push(format!(
                "projector latency through {}: {:.1} ms at most over {} trials (the plan allows {:.1} ms a show)",
                l.camera,
                l.max_secs * 1e3,
                l.trials_secs.len(),
                l.planned_secs * 1e3
            )),
            Document::Choice(_) | Document::Descriptor(_) => {}
        }
    }
    println!("run {}", run.path.display());
    if let Some(m) = &manifest {
        println!("state {:?}, exit {:?}", m.state, m.exit_status);
    }
    let frames: usize = rows.values().map(|r| r.frames).sum();
    let skipped = if not_captured > 0 { format!(" ({not_captured} not needed: probe levels with nothing to show at their pose)") } else { String::new() };
    println!("poses {}/{}, frames {}/{}{skipped}, planned steps {}", rows.len(), planned.0, frames, planned.2, planned.1);
    for l in &latencies {
        println!("{l}");
    }
    if journal.torn_tail || journal.committed_docs < journal.docs.len() {
        println!("WARNING: the journal has an uncommitted tail; run `vilcap recover` on it");
    }
    println!("{:>5} {:>7} {:>10} {:>12} {:>12} {:>14} {:>8}", "pose", "frames", "saturated", "clock_end_s", "planned_s", "mean_H_cps", "lamp");
    for r in rows.values() {
        let lamp = r.lamp_factor.map_or_else(|| "-".to_string(), |f| format!("{f:.4}"));
        println!(
            "{:>5} {:>7} {:>10} {:>12.3} {:>12.3} {:>14.1} {:>8}",
            r.index, r.frames, r.saturated, r.clock_end_secs, r.planned_end_secs, r.mean_value, lamp
        );
    }
    if !designs.is_empty() {
        println!("multiplexing designs (predicted var(H) at the reference point, (e/s)²):");
        for (pose, camera, d) in &designs {
            let how = if d.chosen { "chosen" } else { "named by the plan" };
            let runner_up = d.ranking.get(1).and_then(|(name, v)| v.map(|v| format!("; next {name} at {v:.4e}"))).unwrap_or_default();
            println!("  pose {pose:>4} {camera}: {} ({how}), {:.4e}{runner_up}", d.kind, d.predicted_var_h_e2_per_s2);
        }
    }
    println!("events and errors:");
    for p in &problems {
        println!("  {p}");
    }
    if let Some(dir) = &args.png {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut previous = 0.0;
        let durations: Vec<f64> = rows
            .values()
            .map(|r| {
                let d = r.clock_end_secs - previous;
                previous = r.clock_end_secs;
                d
            })
            .collect();
        bar_chart(&dir.join("pose_durations_secs.png"), &durations)?;
        bar_chart(&dir.join("pose_mean_values.png"), &rows.values().map(|r| r.mean_value).collect::<Vec<_>>())?;
        bar_chart(&dir.join("frames_per_pose.png"), &rows.values().map(|r| r.frames as f64).collect::<Vec<_>>())?;
        bar_chart(&dir.join("saturated_pixels_per_pose.png"), &rows.values().map(|r| r.saturated as f64).collect::<Vec<_>>())?;
        let last_pose = rows.keys().chain(interruptions_per_pose.keys()).max().copied().unwrap_or(0);
        let interruptions: Vec<f64> = (0..=last_pose).map(|p| interruptions_per_pose.get(&p).copied().unwrap_or(0.0)).collect();
        bar_chart(&dir.join("interruptions_per_pose.png"), &interruptions)?;
        println!("plots written to {}", dir.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// One bar per pose, scaled to the largest value; the file name says what is plotted
/// and the text report gives the numbers.
fn bar_chart(path: &Path, values: &[f64]) -> Result<()> {
    let (w, h) = (640u32, 240u32);
    let mut img = image::RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    let max = values.iter().cloned().fold(0.0f64, f64::max);
    let n = values.len().max(1) as u32;
    let slot = (w - 20) / n;
    for (i, v) in values.iter().enumerate() {
        let bar_h = if max > 0.0 { ((v.max(0.0) / max) * (h - 20) as f64) as u32 } else { 0 };
        let x0 = 10 + i as u32 * slot;
        for x in x0..(x0 + slot.saturating_sub(2).max(1)).min(w) {
            for y in (h - 10 - bar_h)..(h - 10) {
                img.put_pixel(x, y, image::Rgb([40, 90, 160]));
            }
        }
    }
    for x in 0..w {
        img.put_pixel(x, h - 10, image::Rgb([0, 0, 0]));
    }
    img.save(path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
