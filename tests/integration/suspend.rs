//! Suspension: a camera link cut mid-pose suspends the run (rig made safe, partial
//! pose dropped); when the link is back and stays back, the pose is captured again
//! and the run completes with the records of an uninterrupted run. The test builds
//! the simulated devices itself (`support::start_session_on_sim`) to hold the
//! camera's handle during the run: `runner::start_run` offers no way to reach them.

use crate::support::{plain, retry_busy, start_session_on_sim, two_poses_plan};
use std::sync::{Arc, Mutex};
use vilcap::engine::{Observation, ObserverAction, SuspendPolicy};
use vilcap::records::{comparable_records, read_journal, read_manifest, Document, ExitStatus, InterruptionKind, RunState};
use vilcap::runner::start_run;
use vilcap_api::LifecycleState;
use vilcap_sim::SimHandles;

#[derive(Debug, Clone, PartialEq)]
struct Check {
    checks: usize,
    clear: bool,
    projector_blank: bool,
    pan_tilt_moving: bool,
}

/// Cut the camera's link after step 7 of pose 1 (one frame grabbed, the second next); restore it
/// at suspend check `restore_at` (never, if `None`).
fn cutting_run(restore_at: Option<usize>, policy: SuspendPolicy) -> (vilcap::records::RunDir, SimHandles, vilcap::engine::SessionOutcome, Vec<Check>, tempfile::TempDir) {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let slot: Arc<Mutex<Option<SimHandles>>> = Arc::new(Mutex::new(None));
    let checks: Arc<Mutex<Vec<Check>>> = Arc::new(Mutex::new(Vec::new()));
    let (slot2, checks2) = (slot.clone(), checks.clone());
    let observer: vilcap::engine::Observer = Box::new(move |o| {
        let guard = slot2.lock().unwrap();
        let sim = guard.as_ref().expect("handles are set before the run");
        match o {
            Observation::StepDone { pose: 1, step: 7 } if checks2.lock().unwrap().is_empty() => sim.cameras[0].cut_link(true),
            Observation::SuspendCheck { pose, checks, clear } => {
                assert_eq!(*pose, 1, "suspended at the wrong pose");
                checks2.lock().unwrap().push(Check {
                    checks: *checks,
                    clear: *clear,
                    projector_blank: sim.projector.state().blank,
                    pan_tilt_moving: sim.pan_tilt.state().moving,
                });
                if Some(*checks) == restore_at {
                    sim.cameras[0].cut_link(false);
                }
            }
            _ => {}
        }
        ObserverAction::Continue
    });
    let slot3 = slot.clone();
    let (run, sim, outcome) = start_session_on_sim(
        &plan,
        &rig,
        &tmp.path().join("runs"),
        move |h| *slot3.lock().unwrap() = Some(h.clone()),
        Some(observer),
        policy,
    );
    let outcome = outcome.unwrap();
    let checks = checks.lock().unwrap().clone();
    (run, sim, outcome, checks, tmp)
}

#[test]
fn a_camera_link_cut_mid_pose_suspends_and_the_run_completes_as_if_uninterrupted() {
    let policy = SuspendPolicy { poll_secs: 0.5, clear_for_secs: 2.0, give_up_after_secs: 60.0 };
    let (run, sim, outcome, checks, tmp) = cutting_run(Some(3), policy);
    assert_eq!(outcome.exit, ExitStatus::Done, "{}", outcome.reason);
    assert_eq!(outcome.poses_done, 3);

    // Suspended: checks 1..=3 see the link down, then clear ones until 2 s of clear.
    assert!(checks.len() >= 4, "{checks:?}");
    for (i, c) in checks.iter().enumerate() {
        assert_eq!(c.checks, i + 1, "{checks:?}");
        assert_eq!(c.clear, i >= 3, "check {} saw clear={} ({checks:?})", c.checks, c.clear);
        assert!(c.projector_blank, "projector lit while suspended: {checks:?}");
        assert!(!c.pan_tilt_moving, "pan/tilt moving while suspended: {checks:?}");
    }
    let clear = checks.iter().filter(|c| c.clear).count();
    let needed = (policy.clear_for_secs / policy.poll_secs) as usize;
    assert!(clear >= needed && clear <= needed + 1, "resumed after {clear} clear checks (hysteresis needs {needed}): {checks:?}");

    // The records say suspend, then unsuspend, both at pose 1, and the pose's events
    // are committed once.
    let journal = read_journal(&run.journal_path()).unwrap();
    let interruptions: Vec<(InterruptionKind, Option<usize>)> = journal
        .committed()
        .iter()
        .filter_map(|d| match d {
            Document::Interruption(i) => Some((i.what, i.pose_index)),
            _ => None,
        })
        .collect();
    assert_eq!(interruptions, vec![(InterruptionKind::Suspend, Some(1)), (InterruptionKind::Unsuspend, Some(1))]);
    let m = read_manifest(&run).unwrap();
    assert_eq!((m.state, m.exit_status, m.poses_done), (RunState::Done, Some(ExitStatus::Done), 3));

    // Same records as a run that never lost its camera.
    let (plan, rig) = two_poses_plan(tmp.path());
    let straight = start_run(&plan, &rig, &tmp.path().join("straight"), true, plain()).unwrap();
    assert_eq!(straight.outcome.exit, ExitStatus::Done);
    assert_eq!(comparable_records(&run).unwrap(), comparable_records(&straight.run).unwrap());

    // The rig ended safe; the dropped partial pose's grab never happened twice.
    let cam = sim.cameras[0].state();
    assert!(!cam.streaming && cam.lifecycle == LifecycleState::Finalized, "{cam:?}");
    // 6 frames committed plus the one grabbed in pose 1 before the cut, and the
    // ambient-light check's dark frames: one before each pose started (0, 1, 1 again,
    // 2) and one at every suspend check that found the link back; and the 4 of the
    // latency measurement at bring-up.
    let clear_checks = checks.iter().filter(|c| c.clear).count() as u64;
    assert_eq!(cam.frames_grabbed, 7 + 4 + clear_checks + 4, "{checks:?}");
    assert!(sim.projector.state().blank);
}

#[test]
fn a_link_that_never_comes_back_gives_up_and_the_failed_cleanup_is_broken() {
    let policy = SuspendPolicy { poll_secs: 0.5, clear_for_secs: 2.0, give_up_after_secs: 3.0 };
    let (run, sim, outcome, checks, tmp) = cutting_run(None, policy);
    // Give up → abort; the cleanup cannot stop a camera it cannot reach → broken.
    assert_eq!(outcome.exit, ExitStatus::Broken, "{}", outcome.reason);
    assert_eq!(outcome.poses_done, 1);
    assert!(outcome.reason.contains("suspended longer than"), "{}", outcome.reason);
    assert!(checks.iter().all(|c| !c.clear), "{checks:?}");
    let n = checks.len();
    assert!((6..=8).contains(&n), "{n} checks for a 3 s give-up at 0.5 s polls: {checks:?}");
    let m = read_manifest(&run).unwrap();
    assert_eq!((m.state, m.exit_status), (RunState::Broken, Some(ExitStatus::Broken)));
    // What could be made safe was: dark projector, parked, finalized pan/tilt.
    let pj = sim.projector.state();
    assert!(pj.blank && pj.lifecycle == LifecycleState::Finalized, "{pj:?}");
    let pt = sim.pan_tilt.state();
    assert!(!pt.moving && pt.lifecycle == LifecycleState::Finalized && pt.torque_enabled, "{pt:?}");
    assert!(pt.position.pan_rad.abs() < 1e-9 && pt.position.tilt_rad.abs() < 1e-9, "not parked: {pt:?}");

    // With the cable back (fresh devices), the broken run resumes to the records of
    // a run that never lost its camera.
    let r = retry_busy(|| vilcap::runner::resume_run(&run, plain())).unwrap();
    assert_eq!(r.outcome.exit, ExitStatus::Done, "{}", r.outcome.reason);
    let (plan, rig) = two_poses_plan(tmp.path());
    let straight = start_run(&plan, &rig, &tmp.path().join("straight"), true, plain()).unwrap();
    assert_eq!(comparable_records(&run).unwrap(), comparable_records(&straight.run).unwrap());
}

#[test]
fn room_light_before_a_pose_suspends_until_it_is_gone_and_changes_no_record() {
    let policy = SuspendPolicy { poll_secs: 0.5, clear_for_secs: 1.0, give_up_after_secs: 60.0 };
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    assert!(rig.rig.suspenders.is_some(), "the sim rig checks for ambient light");
    let reference = start_run(&plan, &rig, &tmp.path().join("reference"), true, plain()).unwrap();
    let slot: Arc<Mutex<Option<SimHandles>>> = Arc::new(Mutex::new(None));
    let (slot2, slot3) = (slot.clone(), slot.clone());
    let checks = Arc::new(Mutex::new(Vec::new()));
    let checks2 = checks.clone();
    let observer: vilcap::engine::Observer = Box::new(move |o| {
        let guard = slot2.lock().unwrap();
        let sim = guard.as_ref().expect("handles are set before the run");
        match o {
            // The last step of pose 0 (its checkpoint): a door opens before pose 1.
            Observation::StepDone { pose: 0, step: 9 } => sim.cameras[0].set_ambient_electrons_per_sec(1e6),
            Observation::SuspendCheck { checks, clear, .. } => {
                checks2.lock().unwrap().push(*clear);
                if *checks == 2 {
                    sim.cameras[0].set_ambient_electrons_per_sec(0.0);
                }
            }
            _ => {}
        }
        ObserverAction::Continue
    });
    let (run, _sim, outcome) = start_session_on_sim(
        &plan,
        &rig,
        &tmp.path().join("runs"),
        move |h| *slot3.lock().unwrap() = Some(h.clone()),
        Some(observer),
        policy,
    );
    let outcome = outcome.unwrap();
    assert_eq!(outcome.exit, ExitStatus::Done, "{}", outcome.reason);
    let checks = checks.lock().unwrap().clone();
    assert_eq!(&checks[..2], &[false, false], "the light is seen while it is on: {checks:?}");
    assert!(checks[2..].iter().all(|c| *c) && checks.len() >= 4, "and clear for the hysteresis after: {checks:?}");
    let journal = read_journal(&run.journal_path()).unwrap();
    let suspends: Vec<_> = journal
        .docs
        .iter()
        .filter_map(|d| match d {
            Document::Interruption(i) if i.what == InterruptionKind::Suspend => Some(i.reason.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(suspends.len(), 1);
    assert!(suspends[0].contains("ambient light"), "{suspends:?}");
    assert_eq!(comparable_records(&run).unwrap(), comparable_records(&reference.run).unwrap());
}
