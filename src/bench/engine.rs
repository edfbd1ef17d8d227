//! The engine's figures: the dry run's schedule against the plan, resumed and
//! recovered records against an uninterrupted run's, and wall times of dry runs.
//! Tests call the same functions at the sizes they state.

use crate::bench::figure::{Bound, Figure, Kind};
use crate::embedded::{SIM_CALIBRATION, SIM_RIG, SIM_RIG_NAME};
use crate::engine::{ControlAction, ControlRequest, EngineError, ObserverAction};
use crate::plan::{compile, resolve_rig, step_secs, CompileOptions, Plan, SequenceSource, Step};
use crate::records::{comparable_records, read_journal, Document, EventData, ExitStatus, RealStorage, RunDir};
use crate::runner::{recover_run, resume_run, start_run, RunError, RunOptions};
use std::path::Path;
use std::time::Instant;
use vilcap_scene::LoadedRig;

/// A sequence of `poses` views on the sim rig, one lit and one black frame each.
pub fn views_sequence(poses: usize) -> String {
    let views: Vec<String> = (0..poses).map(|i| format!("[{:.1}, {:.1}]", -100.0 + 200.0 * i as f64 / poses.max(1) as f64, (i % 3) as f64 * 10.0)).collect();
    format!(
        r#"format_version = 1
name = "bench-{poses}-poses"
rig = "sim"
seed = 11
settle_secs = 0.1
speed_deg_per_sec = 50.0
accel_deg_per_sec2 = 100.0

[[patterns]]
name = "white"
drive = [1.0, 1.0, 1.0]
exposure_secs = 0.01
weight = 1.0

[[patterns]]
name = "black"
drive = [0.0, 0.0, 0.0]
exposure_secs = 0.01
weight = -1.0

[[segments]]
kind = "views"
views_deg = [{}]
"#,
        views.join(", ")
    )
}

fn sim_rig() -> Result<LoadedRig, String> {
    LoadedRig::from_embedded(SIM_RIG_NAME, SIM_RIG, SIM_CALIBRATION).map_err(|e| e.to_string())
}

pub fn plan_of(text: &str, name: &str) -> Result<(Plan, LoadedRig), String> {
    let seq = SequenceSource { text: text.to_string(), source: format!("embedded:bench/{name}.toml"), folder: None };
    let rig = sim_rig()?;
    let opts = CompileOptions { dry_run: true, calibration_root: "calibration".into() };
    let plan = compile(&seq, &rig, &opts).map_err(|e| e.to_string())?;
    Ok((plan, rig))
}

pub fn demo_plan() -> Result<(Plan, LoadedRig), String> {
    let seq = SequenceSource::embedded_demo();
    let opts = CompileOptions { dry_run: true, calibration_root: "calibration".into() };
    let rig = resolve_rig(&seq, &opts).map_err(|e| e.to_string())?;
    Ok((compile(&seq, &rig, &opts).map_err(|e| e.to_string())?, rig))
}

/// Largest difference between a pose's commit time on the virtual clock and its
/// planned end, over a dry run of `plan`.
pub fn schedule_error_secs(plan: &Plan, rig: &LoadedRig, runs_root: &Path) -> Result<f64, String> {
    let r = start_run(plan, rig, runs_root, true, RunOptions::default()).map_err(|e| e.to_string())?;
    if r.outcome.exit != ExitStatus::Done {
        return Err(format!("dry run ended {:?}: {}", r.outcome.exit, r.outcome.reason));
    }
    let docs = read_journal(&r.run.journal_path()).map_err(|e| e.to_string())?.docs;
    let mut committed_at = std::collections::BTreeMap::new();
    // Frames grabbed again (late, or saturated and shortened) take time the plan does
    // not have: per step, from the first rejected frame's start to the used one's, and
    // the used frame's exposure against the planned one. The schedule is judged without it,
    // and without the time skipped probe levels did not take.
    let mut first_rejected = std::collections::BTreeMap::new();
    let mut unplanned_secs: std::collections::BTreeMap<usize, f64> = std::collections::BTreeMap::new();
    let mut worst: f64 = 0.0;
    for d in &docs {
        match d {
            Document::Event(e) => match &e.data {
                EventData::RejectedFrame { camera, pattern, exposure_start, .. } => {
                    first_rejected.entry((e.pose_index, camera.clone(), *pattern)).or_insert(*exposure_start);
                }
                EventData::Frame { camera, pattern, exposure_start, exposure_secs, .. } => {
                    if let Some(first) = first_rejected.remove(&(e.pose_index, camera.clone(), *pattern)) {
                        let planned = plan.patterns.get(*pattern).map_or(0.0, |p| p.exposure_secs);
                        *unplanned_secs.entry(e.pose_index).or_insert(0.0) += exposure_start.secs_since(first) + exposure_secs - planned;
                    }
                }
                EventData::PoseResult { camera, skipped_patterns, .. } => {
                    committed_at.insert(e.pose_index, e.timestamps.clock);
                    // Probe levels with nothing to show were not shown or grabbed: the
                    // plan's show and grab for each, for this camera, were not spent.
                    let at = crate::plan::View { pan_rad: 0.0, tilt_rad: 0.0 };
                    for p in skipped_patterns {
                        let not_taken = [Step::ShowPattern { pattern: *p, frame_code: 0 }, Step::Grab { camera: camera.clone(), pattern: *p }];
                        let secs: f64 = not_taken.iter().map(|s| step_secs(&plan.template, &plan.patterns, at, s)).sum();
                        *unplanned_secs.entry(e.pose_index).or_insert(0.0) -= secs;
                    }
                }
            },
            Document::Checkpoint(c) => {
                let at = committed_at.get(&c.pose_index).ok_or("checkpoint without a pose result")?;
                let extra = unplanned_secs.get(&c.pose_index).copied().unwrap_or(0.0);
                worst = worst.max((at.secs_f64() - extra - c.planned_end.secs_f64()).abs());
            }
            _ => {}
        }
    }
    Ok(worst)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interrupt {
    Pause,
    Stop,
    Abort,
    Crash,
}

/// Run `plan` interrupted at the `at`-th observation, then recover (after a crash) and
/// resume until done. Returns the run folder.
pub fn interrupted_run(plan: &Plan, rig: &LoadedRig, runs_root: &Path, how: Interrupt, at: usize) -> Result<RunDir, String> {
    let mut seen = 0usize;
    let observer = Box::new(move |_: &crate::engine::Observation<'_>| {
        seen += 1;
        if seen != at {
            return ObserverAction::Continue;
        }
        match how {
            Interrupt::Pause => ObserverAction::Request(ControlRequest::new(ControlAction::Pause, "bench")),
            Interrupt::Stop => ObserverAction::Request(ControlRequest::new(ControlAction::Stop, "bench")),
            Interrupt::Abort => ObserverAction::Request(ControlRequest::new(ControlAction::Abort, "bench")),
            Interrupt::Crash => ObserverAction::Crash,
        }
    });
    std::fs::create_dir_all(runs_root).map_err(|e| e.to_string())?;
    let before: Vec<_> = RunDir::list(runs_root).map_err(|e| e.to_string())?.into_iter().map(|r| r.path).collect();
    let opts = RunOptions { observer: Some(observer), ..RunOptions::default() };
    let run = match start_run(plan, rig, runs_root, true, opts) {
        Ok(r) => r.run,
        Err(RunError::Engine(EngineError::SimulatedCrash)) => {
            let run = RunDir::list(runs_root)
                .map_err(|e| e.to_string())?
                .into_iter()
                .find(|r| !before.contains(&r.path))
                .ok_or("crashed run left no folder")?;
            recover_run(&run, &RealStorage).map_err(|e| e.to_string())?;
            run
        }
        Err(e) => return Err(e.to_string()),
    };
    // One resume must finish the run: every interruption here is a single one.
    match resume_run(&run, RunOptions::default()) {
        Ok(r) if r.outcome.exit == ExitStatus::Done => Ok(run),
        Ok(r) => Err(format!("resume ended {:?}: {}", r.outcome.exit, r.outcome.reason)),
        // The interruption came after the last pose: the first session completed.
        Err(RunError::Complete { .. }) => Ok(run),
        Err(e) => Err(e.to_string()),
    }
}

/// Documents that differ between an uninterrupted run and runs interrupted each way at
/// each of `points` observations.
pub fn resume_mismatches(plan: &Plan, rig: &LoadedRig, runs_root: &Path, how: Interrupt, points: &[usize]) -> Result<usize, String> {
    let reference = start_run(plan, rig, &runs_root.join("reference"), true, RunOptions::default()).map_err(|e| e.to_string())?;
    let expected = comparable_records(&reference.run).map_err(|e| e.to_string())?;
    let mut mismatched = 0;
    for &k in points {
        let run = interrupted_run(plan, rig, &runs_root.join(format!("{how:?}-{k}")), how, k)?;
        let got = comparable_records(&run).map_err(|e| e.to_string())?;
        let differ = expected.iter().zip(&got).filter(|(a, b)| a != b).count() + expected.len().abs_diff(got.len());
        if differ > 0 {
            tracing::error!("{how:?} at observation {k}: {differ} document(s) differ");
        }
        mismatched += differ;
    }
    Ok(mismatched)
}

pub fn figures(accuracy: bool, timing: bool, scratch: &Path) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if accuracy {
        let (demo, rig) = demo_plan()?;
        let err = schedule_error_secs(&demo, &rig, &scratch.join("schedule"))?;
        out.push(Figure::new("demo_schedule_error_secs", err, "s", Bound::AtMost(1e-6), Kind::Accuracy));
        let (small, rig) = plan_of(&views_sequence(2), "two")?;
        // Observations of the two-pose plan: every journal append and every step.
        let points: Vec<usize> = (1..=40).step_by(3).collect();
        for how in [Interrupt::Pause, Interrupt::Stop, Interrupt::Abort, Interrupt::Crash] {
            let n = resume_mismatches(&small, &rig, &scratch.join(format!("{how:?}")), how, &points)?;
            out.push(Figure::new(
                &format!("{}_then_resume_mismatched_documents_count", format!("{how:?}").to_lowercase()),
                n as f64,
                "count",
                Bound::AtMost(0.0),
                Kind::Accuracy,
            ));
        }
    }
    if timing {
        let (ten, rig) = plan_of(&views_sequence(10), "ten")?;
        let t = Instant::now();
        let r = start_run(&ten, &rig, &scratch.join("ten"), true, RunOptions::default()).map_err(|e| e.to_string())?;
        let wall = t.elapsed().as_secs_f64();
        if r.outcome.exit != ExitStatus::Done {
            return Err(format!("10-pose dry run ended {:?}", r.outcome.exit));
        }
        out.push(Figure::new("dry_run_10_poses_wall_secs", wall, "s", Bound::AtMost(1.0), Kind::Timing));
        out.push(Figure::new("dry_run_10_poses_clock_secs", r.clock_secs, "s", Bound::Reported, Kind::Timing));
        let (demo, rig) = demo_plan()?;
        let t = Instant::now();
        start_run(&demo, &rig, &scratch.join("demo"), true, RunOptions::default()).map_err(|e| e.to_string())?;
        out.push(Figure::new("demo_dry_run_wall_secs", t.elapsed().as_secs_f64(), "s", Bound::AtMost(120.0), Kind::Timing));
    }
    Ok(out)
}
