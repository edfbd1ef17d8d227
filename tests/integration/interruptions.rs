//! Interrupt the TWO_POSES run at every observation, in every way a run can be
//! interrupted, then resume it to the end: the records and the pose files are the
//! same as an uninterrupted run's.

use crate::support::{plain, act_at, exr_contents, retry_busy, single_run_dir, tree_hashes, two_poses_plan};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use vilcap::engine::{ControlAction, ControlRequest, EngineError, ObserverAction, PauseBehavior};
use vilcap::plan::Plan;
use vilcap::records::{comparable_records, read_journal, read_manifest, Document, ExitStatus, RealStorage, RunDir, RunState};
use vilcap::runner::{recover_run, resume_run, start_run, RunError, RunOptions};
use vilcap_scene::LoadedRig;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Pause,
    Stop,
    Abort,
    Crash,
}


struct Reference {
    records: Vec<serde_json::Value>,
    poses: BTreeMap<String, vilcap::records::ExrImage>,
    pose_bytes: BTreeMap<String, String>,
    frames: BTreeMap<String, vilcap::records::ExrImage>,
    observations: usize,
}

fn reference(plan: &Plan, rig: &LoadedRig, root: &std::path::Path) -> Reference {
    let seen = Arc::new(AtomicUsize::new(0));
    let opts = RunOptions { observer: Some(act_at(0, seen.clone(), || ObserverAction::Continue)), ..plain() };
    let r = start_run(plan, rig, root, true, opts).unwrap();
    assert_eq!(r.outcome.exit, ExitStatus::Done, "{}", r.outcome.reason);
    assert_eq!(r.outcome.poses_done, 3);
    let poses = exr_contents(&r.run.path.join("poses"));
    assert_eq!(poses.len(), 3, "one result per pose: {poses:?}");
    Reference {
        records: comparable_records(&r.run).unwrap(),
        pose_bytes: tree_hashes(&r.run.path.join("poses")),
        poses,
        frames: exr_contents(&r.run.path.join("frames")),
        observations: seen.load(Ordering::SeqCst),
    }
}

/// Run once with the interruption at observation `k`, then resume to the end.
/// Returns the run and the number of sessions it took.
fn interrupted_then_resumed(plan: &Plan, rig: &LoadedRig, root: &std::path::Path, kind: Kind, k: usize) -> (RunDir, usize) {
    let seen = Arc::new(AtomicUsize::new(0));
    let act = move || match kind {
        Kind::Pause => ObserverAction::Request(ControlRequest::new(ControlAction::Pause, "test")),
        Kind::Stop => ObserverAction::Request(ControlRequest::new(ControlAction::Stop, "test")),
        Kind::Abort => ObserverAction::Request(ControlRequest::new(ControlAction::Abort, "test")),
        Kind::Crash => ObserverAction::Crash,
    };
    let opts = RunOptions { observer: Some(act_at(k, seen.clone(), act)), pause: PauseBehavior::Exit, ..plain() };
    let first = start_run(plan, rig, root, true, opts);
    let fired = seen.load(Ordering::SeqCst) >= k;
    let run = match (kind, first) {
        (Kind::Crash, Err(RunError::Engine(EngineError::SimulatedCrash))) => {
            assert!(fired, "{kind:?}@{k}: crashed without the observer asking");
            let run = single_run_dir(root);
            retry_busy(|| recover_run(&run, &RealStorage)).unwrap_or_else(|e| panic!("{kind:?}@{k}: recover: {e}"));
            run
        }
        (_, Ok(r)) => {
            let expected = match (kind, fired) {
                (_, false) => vec![ExitStatus::Done],
                // A request may arrive too late to act on (after the last pose), or a
                // pause may be pending when the last pose reaches its checkpoint.
                (Kind::Pause, true) => vec![ExitStatus::Paused, ExitStatus::Done],
                (Kind::Stop, true) => vec![ExitStatus::Stopped, ExitStatus::Done],
                (Kind::Abort, true) => vec![ExitStatus::Failed, ExitStatus::Done],
                (Kind::Crash, true) => panic!("{kind:?}@{k}: the observer crashed the run but start_run returned Ok"),
            };
            assert!(expected.contains(&r.outcome.exit), "{kind:?}@{k}: first session exited {:?} ({})", r.outcome.exit, r.outcome.reason);
            let m = read_manifest(&r.run).unwrap();
            assert_eq!(m.poses_done, r.outcome.poses_done, "{kind:?}@{k}: manifest poses_done");
            r.run
        }
        (_, Err(e)) => panic!("{kind:?}@{k}: first session failed: {e}"),
    };
    let mut sessions = 1;
    loop {
        let replayed = read_journal(&run.journal_path()).unwrap();
        let done = replayed
            .committed()
            .iter()
            .rev()
            .find_map(|d| match d {
                Document::Stop(s) => Some(s.exit_status),
                Document::Checkpoint(_) => Some(ExitStatus::Broken), // a pose after the last stop: not closed
                _ => None,
            })
            == Some(ExitStatus::Done);
        if done {
            break;
        }
        assert!(sessions < 4, "{kind:?}@{k}: not done after {sessions} sessions");
        let r = retry_busy(|| resume_run(&run, plain())).unwrap_or_else(|e| panic!("{kind:?}@{k}: resume {sessions}: {e}"));
        sessions += 1;
        assert_eq!(r.outcome.exit, ExitStatus::Done, "{kind:?}@{k}: resumed session exited {:?} ({})", r.outcome.exit, r.outcome.reason);
    }
    (run, sessions)
}

fn every_observation(kind: Kind) {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let reference = reference(&plan, &rig, &tmp.path().join("reference"));
    assert!(reference.observations > 10, "only {} observations", reference.observations);

    let mut failures = Vec::new();
    let mut interrupted = BTreeMap::<&str, usize>::new();
    {
        // One past the last observation too: the run just completes.
        for k in 1..=reference.observations + 1 {
            let root = tmp.path().join(format!("{kind:?}-{k}"));
            let (run, sessions) = interrupted_then_resumed(&plan, &rig, &root, kind, k);
            if sessions > 1 {
                *interrupted.entry(match kind {
                    Kind::Pause => "pause",
                    Kind::Stop => "stop",
                    Kind::Abort => "abort",
                    Kind::Crash => "crash",
                }).or_default() += 1;
            }
            let records = comparable_records(&run).unwrap();
            if records != reference.records {
                let first = records.iter().zip(&reference.records).position(|(a, b)| a != b);
                failures.push(format!(
                    "{kind:?}@{k}: records differ ({} vs {} documents; first difference at {first:?}: {:?} vs {:?})",
                    records.len(),
                    reference.records.len(),
                    first.and_then(|i| records.get(i)),
                    first.and_then(|i| reference.records.get(i)),
                ));
            }
            // The same files, with the same decoded pixels and attributes (byte identity
            // is checked separately: `identical_dry_runs_write_byte_identical_pose_files`).
            let pose_bytes = tree_hashes(&run.path.join("poses"));
            // Decoding is slow: only where the bytes differ.
            let poses = if pose_bytes == reference.pose_bytes { reference.poses.clone() } else { exr_contents(&run.path.join("poses")) };
            if poses.keys().ne(reference.poses.keys()) {
                failures.push(format!("{kind:?}@{k}: pose files {:?} vs {:?}", poses.keys(), reference.poses.keys()));
            } else if poses != reference.poses {
                let differ: Vec<_> = poses.iter().filter(|(n, c)| reference.poses[*n] != **c).map(|(n, _)| n).collect();
                failures.push(format!("{kind:?}@{k}: pose file contents differ: {differ:?}"));
            }
            let frames = exr_contents(&run.path.join("frames"));
            if frames != reference.frames {
                failures.push(format!("{kind:?}@{k}: raw frame files differ: {:?} vs {:?}", frames.keys(), reference.frames.keys()));
            }
            let m = read_manifest(&run).unwrap();
            if (m.state, m.exit_status, m.poses_done) != (RunState::Done, Some(ExitStatus::Done), 3) {
                failures.push(format!(
                    "{kind:?}@{k}: final manifest says {:?}/{:?}, {} poses done (pid {:?})",
                    m.state, m.exit_status, m.poses_done, m.pid
                ));
            }
        }
    }
    // The interruptions really interrupted: all but the late ones took more than one session.
    assert!(interrupted.values().sum::<usize>() > reference.observations / 2, "{kind:?}: {interrupted:?}");
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn a_pause_at_any_observation_then_resume_gives_the_uninterrupted_records() {
    every_observation(Kind::Pause);
}

#[test]
fn a_stop_at_any_observation_then_resume_gives_the_uninterrupted_records() {
    every_observation(Kind::Stop);
}

#[test]
fn an_abort_at_any_observation_then_resume_gives_the_uninterrupted_records() {
    every_observation(Kind::Abort);
}

#[test]
fn a_crash_at_any_observation_then_recover_and_resume_gives_the_uninterrupted_records() {
    every_observation(Kind::Crash);
}

/// A dry run is a function of its plan: two runs of one plan write the same pose files,
/// byte for byte (so `sha256sum poses/*`, rsync and dedup agree, not only a decoder).
#[test]
fn identical_dry_runs_write_byte_identical_pose_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let runs: Vec<BTreeMap<String, String>> = (0..4)
        .map(|i| {
            let r = start_run(&plan, &rig, &tmp.path().join(format!("r{i}")), true, plain()).unwrap();
            assert_eq!(r.outcome.exit, ExitStatus::Done);
            tree_hashes(&r.run.path.join("poses"))
        })
        .collect();
    assert_eq!(runs[0].len(), 3);
    for (i, r) in runs.iter().enumerate().skip(1) {
        let differ: Vec<&String> = r.iter().filter(|(n, h)| runs[0].get(*n) != Some(h)).map(|(n, _)| n).collect();
        assert!(differ.is_empty(), "run {i}: these pose files differ in bytes from run 0's (same decoded pixels): {differ:?}");
    }
}
