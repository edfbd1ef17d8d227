//! The demo dry run, end to end through the real engine on the plain simulators.

use crate::support::{demo_plan, plain};
use vilcap::records::{read_journal, Document, EventData, ExitStatus};
use vilcap::runner::{start_run, RunOptions};

#[test]
fn the_demo_dry_run_completes_every_pose_and_its_schedule_matches_the_plan() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = demo_plan();
    let result = start_run(&plan, &rig, tmp.path(), true, plain()).unwrap();
    assert_eq!(result.outcome.exit, ExitStatus::Done, "{}", result.outcome.reason);
    assert_eq!(result.outcome.poses_done, plan.totals.poses);
    let journal = read_journal(&result.run.journal_path()).unwrap();
    let checkpoints = journal.docs.iter().filter(|d| matches!(d, Document::Checkpoint(_))).count();
    let frames = journal.docs.iter().filter(|d| matches!(d, Document::Event(e) if e.stream == "frames")).count();
    assert_eq!(checkpoints, plan.totals.poses);
    // Every planned frame was grabbed, except those of probe levels with nothing to
    // show at their pose, which each pose result names.
    let skipped: usize = journal
        .docs
        .iter()
        .filter_map(|d| match d {
            Document::Event(e) => match &e.data {
                EventData::PoseResult { skipped_patterns, .. } => Some(skipped_patterns.len()),
                _ => None,
            },
            _ => None,
        })
        .sum();
    assert_eq!(frames + skipped, plan.totals.frames);
    // Each pose's frames enter H with weights that still cancel the black light.
    for pose in 0..plan.totals.poses {
        let sum: f64 = journal
            .docs
            .iter()
            .filter_map(|d| match d {
                Document::Event(e) if e.pose_index == pose => match &e.data {
                    EventData::Frame { weight, .. } => Some(weight.expect("every frame says its weight")),
                    _ => None,
                },
                _ => None,
            })
            .sum();
        assert!(sum.abs() < 1e-9, "pose {pose}: its frames' weights sum to {sum}");
    }
    assert!(matches!(journal.docs.last(), Some(Document::Stop(s)) if s.exit_status == ExitStatus::Done));
    // Every pose's result was written, and the simulated rig ended safe.
    for i in 0..plan.totals.poses {
        assert!(result.run.abs(&result.run.pose_result_rel_path(i, "cam0")).exists(), "pose {i} result");
        let preview = image::open(result.run.abs(&result.run.preview_rel_path(i, "cam0"))).unwrap().to_rgb8();
        assert_eq!(preview.dimensions(), (160, 120), "pose {i} preview a person can look at");
    }
    let sim = result.sim.unwrap();
    assert!(sim.projector.state().blank);
}

#[test]
fn one_and_two_worker_threads_give_the_same_records_bit_for_bit() {
    let (plan, rig) = demo_plan();
    let run_with = |threads: usize| {
        let tmp = tempfile::tempdir().unwrap();
        let r = start_run(&plan, &rig, tmp.path(), true, RunOptions { threads, ..plain() }).unwrap();
        assert_eq!(r.outcome.exit, ExitStatus::Done);
        (vilcap::records::comparable_records(&r.run).unwrap(), tmp)
    };
    let (one, _a) = run_with(1);
    let (two, _b) = run_with(2);
    assert_eq!(one, two);
}
