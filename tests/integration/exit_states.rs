//! The rig's device state after every kind of exit, read from the simulators'
//! handles (device states, not logs), and the run's manifest.

use crate::support::{plain, retry_busy, start_session_on_sim, two_poses_plan};
use vilcap::engine::{ControlAction, ControlRequest, Observation, Observer, ObserverAction, PauseBehavior, SuspendPolicy};
use vilcap::records::{read_journal, read_manifest, Document, ExitStatus, RunDir, RunState};
use vilcap::runner::{resume_run, start_run, RunOptions};
use vilcap_api::LifecycleState;
use vilcap_sim::SimHandles;

const TOL: f64 = 1e-9;

fn deg(pan: f64, tilt: f64) -> (f64, f64) {
    (pan.to_radians(), tilt.to_radians())
}

/// At the done step `step` of pose `pose`, ask for `action`.
fn request_at(pose: usize, step: usize, action: ControlAction) -> Observer {
    let mut sent = false;
    Box::new(move |o| match o {
        Observation::StepDone { pose: p, step: s } if *p == pose && *s == step && !sent => {
            sent = true;
            ObserverAction::Request(ControlRequest::new(action, "test"))
        }
        _ => ObserverAction::Continue,
    })
}

fn run_with(action: Option<(usize, usize, ControlAction)>) -> (RunDir, ExitStatus, usize, SimHandles) {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let opts = RunOptions {
        observer: action.map(|(pose, step, a)| request_at(pose, step, a)),
        pause: PauseBehavior::Exit,
        ..plain()
    };
    let r = start_run(&plan, &rig, &tmp.path().join("runs"), true, opts).unwrap();
    let sim = r.sim.expect("a dry run hands back its simulators");
    // Keep the folder: the caller reads the manifest.
    let _ = tmp.keep();
    (r.run, r.outcome.exit, r.outcome.poses_done, sim)
}

/// What every exit must leave, whatever it was.
fn assert_safe(what: &str, sim: &SimHandles) {
    let pj = sim.projector.state();
    assert!(pj.blank, "{what}: projector not blank: {pj:?}");
    assert_eq!(pj.mean_drive, [0.0; 3], "{what}: projector still emits light");
    assert_eq!(pj.lifecycle, LifecycleState::Finalized, "{what}: projector");
    let pt = sim.pan_tilt.state();
    assert!(!pt.moving, "{what}: pan/tilt still moving: {pt:?}");
    assert_eq!(pt.lifecycle, LifecycleState::Finalized, "{what}: pan/tilt");
    // calibration/sim/rig.toml: torque_after_run = "hold"
    assert!(pt.torque_enabled, "{what}: torque released although the rig says hold");
    assert!(!sim.cameras.is_empty());
    for (i, c) in sim.cameras.iter().enumerate() {
        let c = c.state();
        assert!(!c.streaming, "{what}: camera {i} still streaming");
        assert_eq!(c.lifecycle, LifecycleState::Finalized, "{what}: camera {i}");
    }
}

fn position(sim: &SimHandles) -> (f64, f64) {
    let p = sim.pan_tilt.state().position;
    (p.pan_rad, p.tilt_rad)
}

fn assert_at(what: &str, sim: &SimHandles, (pan, tilt): (f64, f64)) {
    let (p, t) = position(sim);
    assert!((p - pan).abs() < TOL && (t - tilt).abs() < TOL, "{what}: pan/tilt at ({p}, {t}) rad, expected ({pan}, {tilt})");
}

fn assert_manifest(what: &str, run: &RunDir, state: RunState, exit: Option<ExitStatus>, poses_done: usize) {
    let m = read_manifest(run).unwrap();
    assert_eq!(m.state, state, "{what}: manifest state");
    assert_eq!(m.exit_status, exit, "{what}: manifest exit status");
    assert_eq!(m.poses_done, poses_done, "{what}: manifest poses done");
    assert_eq!(m.poses_planned, 3, "{what}");
}

#[test]
fn done_leaves_the_rig_safe_and_parked() {
    let (run, exit, poses, sim) = run_with(None);
    assert_eq!((exit, poses), (ExitStatus::Done, 3));
    assert_safe("done", &sim);
    assert_at("done", &sim, deg(0.0, 0.0));
    assert_manifest("done", &run, RunState::Done, Some(ExitStatus::Done), 3);
    // Frames were really shown and grabbed (the checks above are not vacuous).
    assert!(sim.projector.state().frames_shown > 0);
    // 6 frames of the plan, one dark frame per pose for the ambient-light check, and
    // the 4 of the latency measurement at bring-up (each code seen at once).
    assert_eq!(sim.cameras[0].state().frames_grabbed, 6 + 3 + 4);
    assert_eq!(sim.pan_tilt.state().moves_started, 7, "two moves per pose, then the park");
}

#[test]
fn a_stop_mid_pose_leaves_the_rig_safe_and_parked() {
    let (run, exit, poses, sim) = run_with(Some((1, 4, ControlAction::Stop)));
    assert_eq!((exit, poses), (ExitStatus::Stopped, 1), "the interrupted pose is discarded");
    assert_safe("stopped", &sim);
    assert_at("stopped", &sim, deg(0.0, 0.0));
    assert_eq!(sim.pan_tilt.state().moves_started, 5, "two moves each for poses 0 and 1, then the park");
    assert_manifest("stopped", &run, RunState::Stopped, Some(ExitStatus::Stopped), 1);
}

#[test]
fn an_abort_mid_pose_fails_the_run_and_leaves_the_rig_safe_and_parked() {
    let (run, exit, poses, sim) = run_with(Some((1, 4, ControlAction::Abort)));
    assert_eq!((exit, poses), (ExitStatus::Failed, 1));
    assert_safe("aborted", &sim);
    assert_at("aborted", &sim, deg(0.0, 0.0));
    assert_manifest("aborted", &run, RunState::Failed, Some(ExitStatus::Failed), 1);
}

#[test]
fn a_halt_mid_pose_leaves_the_rig_safe_where_it_was_not_parked() {
    // Step 4 of pose 1: after both moves to (20°, 10°), with the white pattern shown.
    let (run, exit, poses, sim) = run_with(Some((1, 4, ControlAction::Halt)));
    assert_eq!((exit, poses), (ExitStatus::Halted, 1));
    assert_safe("halted", &sim);
    let (p, t) = position(&sim);
    assert!(p.abs() > 0.1 || t.abs() > 0.1, "halted: the pan/tilt was parked at ({p}, {t})");
    assert_at("halted", &sim, deg(20.0, 10.0));
    // Two moves per pose for poses 0 and 1, and no cleanup move.
    assert_eq!(sim.pan_tilt.state().moves_started, 4, "halted: a cleanup move was started");
    assert_manifest("halted", &run, RunState::Halted, Some(ExitStatus::Halted), 1);
}

#[test]
fn a_pause_exit_leaves_the_rig_safe_where_the_last_pose_ended() {
    // A pause asked for in pose 0 takes effect at its checkpoint.
    let (run, exit, poses, sim) = run_with(Some((0, 4, ControlAction::Pause)));
    assert_eq!((exit, poses), (ExitStatus::Paused, 1));
    assert_safe("paused", &sim);
    // No cleanup motion on a pause: still at pose 0's view.
    assert_at("paused", &sim, deg(-20.0, 0.0));
    assert_eq!(sim.pan_tilt.state().moves_started, 2, "paused: a cleanup move was started");
    let m = read_manifest(&run).unwrap();
    assert_eq!(m.state, RunState::Paused);
    assert_eq!(m.poses_done, 1);
    // It resumes to the end from there.
    let r = retry_busy(|| resume_run(&run, plain())).unwrap();
    assert_eq!(r.outcome.exit, ExitStatus::Done, "{}", r.outcome.reason);
    assert_safe("resumed after pause", r.sim.as_ref().unwrap());
    assert_at("resumed after pause", r.sim.as_ref().unwrap(), deg(0.0, 0.0));
}

/// A paused session is a session that ended: it closes its records with a stop
/// document saying `paused` (the form `records::compare` expects of an earlier
/// session) and its manifest names the exit, as every other exit's does. Otherwise
/// `resume_run` takes the paused run for a crashed one and "recovers" it.
#[test]
fn a_pause_exit_closes_its_session_records() {
    let (run, exit, _, _) = run_with(Some((0, 4, ControlAction::Pause)));
    assert_eq!(exit, ExitStatus::Paused);
    let journal = read_journal(&run.journal_path()).unwrap();
    let last = journal.committed().last().cloned();
    assert!(
        matches!(&last, Some(Document::Stop(s)) if s.exit_status == ExitStatus::Paused && s.poses_done == 1),
        "the paused session's journal ends with {last:?}, not a stop document saying paused"
    );
    assert_manifest("paused", &run, RunState::Paused, Some(ExitStatus::Paused), 1);
}

#[test]
fn a_failed_bring_up_leaves_every_device_that_came_up_finalized_and_dark() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    // The camera's link is cut before the run: its configuration fails.
    let (run, sim, outcome) =
        start_session_on_sim(&plan, &rig, &tmp.path().join("runs"), |h| h.cameras[0].cut_link(true), None, SuspendPolicy::default());
    let outcome = outcome.unwrap();
    assert_eq!(outcome.exit, ExitStatus::Failed, "{}", outcome.reason);
    assert_eq!(outcome.poses_done, 0);
    assert!(outcome.reason.contains("bring-up"), "{}", outcome.reason);
    let pj = sim.projector.state();
    assert!(pj.blank && pj.lifecycle == LifecycleState::Finalized, "{pj:?}");
    assert_eq!(pj.frames_shown, 1, "only the cleanup's blank frame was shown");
    let pt = sim.pan_tilt.state();
    assert!(!pt.moving && pt.lifecycle == LifecycleState::Finalized && pt.torque_enabled, "{pt:?}");
    assert_eq!(pt.moves_started, 0, "no motion after a failed bring-up");
    let cam = sim.cameras[0].state();
    assert!(!cam.streaming, "{cam:?}");
    assert_eq!(cam.frames_grabbed, 0);
    assert_ne!(cam.lifecycle, LifecycleState::Active, "{cam:?}");
    assert_manifest("failed bring-up", &run, RunState::Failed, Some(ExitStatus::Failed), 0);
}

/// A run whose bring-up failed still has readable records: a journal that closes
/// with a stop document opens with a start document (Bluesky's start…stop), so
/// `replay` (what `vilcap resume`/status read) understands it.
#[test]
fn a_failed_bring_up_journal_has_a_start_before_its_stop() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let (run, _sim, outcome) =
        start_session_on_sim(&plan, &rig, &tmp.path().join("runs"), |h| h.cameras[0].cut_link(true), None, SuspendPolicy::default());
    assert_eq!(outcome.unwrap().exit, ExitStatus::Failed);
    let journal = read_journal(&run.journal_path()).unwrap();
    let kinds: Vec<&str> = journal
        .docs
        .iter()
        .map(|d| match d {
            Document::Start(_) => "start",
            Document::Stop(_) => "stop",
            _ => "other",
        })
        .collect();
    assert!(kinds.contains(&"stop"), "no stop document: {kinds:?}");
    assert_eq!(kinds.first(), Some(&"start"), "the journal of a failed bring-up is {kinds:?}");
    vilcap::engine::replay::replay(&run).unwrap_or_else(|e| panic!("replay of a failed bring-up run: {e}"));
}
