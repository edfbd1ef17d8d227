//! One session of a run: from bring-up to the cleanup path, executing the plan's
//! poses in order. A run may take several sessions (pause → exit → resume, stop →
//! resume, crash → recover → resume); each continues from the last committed pose.
//!
//! A pose is the unit of work and of commit: its frames are written as it goes (files
//! no committed event names are orphans, removed by recovery), and its events go into
//! the journal in one batch with its checkpoint. Interrupting a pose discards it.

mod commit;
mod descriptors;
mod finish;
mod pause;
mod pose_design;
mod pose_patterns;
mod poses;
mod steps;
mod suspend;
mod sync_check;

use descriptors::{descriptor_frames, descriptor_poses, descriptor_rejected_frames};
use crate::engine::accumulate::{NoiseModel, PoseAccumulator};
use crate::engine::chooser::choose;
use crate::engine::control::{ControlAction, ControlInbox, ControlRequest};
use crate::engine::devices::{bring_up, cleanup, wait_for_motion, ActiveRig, CleanupOptions, DeviceSet};
use crate::engine::replay::Progress;
use crate::engine::state::{EngineEvent, EngineState, StateMachine};
use crate::rig_state::{ApproachDirection, RigStateStore};
use crate::plan::{approach_secs, expand_pose, pose_body_secs, MovePurpose, Plan, PlannedPose, Segment, Step, View};
use crate::records::{
    samples_sha256, utc_now_string, write_frame_exr, write_manifest, write_pose_result_exr, write_preview_png, CheckpointDoc, ChoiceDoc,
    DescriptorDoc, Document, EventData, EventDoc, EventTimestamps, ExitStatus, FieldDescriptor, InterruptionDoc,
    InterruptionKind, Journal, Manifest, Provenance, RecordsError, RunDir, RunState, StartDoc, StopDoc, Storage,
    JOURNAL_FORMAT_VERSION, MANIFEST_FORMAT_VERSION,
};
use std::collections::BTreeMap;
use std::sync::Arc;
use vilcap_api::{
    move_duration_secs, Clock, ClockTime, DeviceError, FrameContent, MoveCommand, PanTiltPosition, ProjectorFrame,
    VirtualClock,
};
use vilcap_scene::rig::RigFile;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PauseBehavior {
    /// Wait (on the wall) for `vilcap resume RUN` from another terminal.
    WaitForResume,
    /// Exit with the paused status; `vilcap resume RUN` continues later.
    Exit,
}

#[derive(Debug, Clone, Copy)]
pub struct SuspendPolicy {
    /// How often a suspended engine checks its condition (clock seconds).
    pub poll_secs: f64,
    /// The condition must stay clear this long before the run resumes (hysteresis).
    pub clear_for_secs: f64,
    /// A suspension longer than this aborts the run.
    pub give_up_after_secs: f64,
}

impl Default for SuspendPolicy {
    fn default() -> Self {
        SuspendPolicy { poll_secs: 0.5, clear_for_secs: 2.0, give_up_after_secs: 600.0 }
    }
}

/// What the engine reports to an observer (tests, progress displays).
#[derive(Debug)]
pub enum Observation<'a> {
    /// A batch of documents is now in the journal.
    Appended { docs: &'a [Document], appends: usize },
    /// A step of a pose is done (its effects may not be committed yet).
    StepDone { pose: usize, step: usize },
    /// A suspended engine checked its condition.
    SuspendCheck { pose: usize, checks: usize, clear: bool },
}

pub enum ObserverAction {
    Continue,
    Request(ControlRequest),
    /// Stop dead, as a power cut would: no cleanup, no further records.
    Crash,
}

pub type Observer = Box<dyn FnMut(&Observation<'_>) -> ObserverAction + Send>;

#[derive(Debug, Clone)]
pub struct Software {
    pub version: String,
    pub git_hash: String,
}

pub struct SessionSetup {
    pub run: RunDir,
    pub plan: Plan,
    pub rig: RigFile,
    pub devices: DeviceSet,
    pub clock: Arc<dyn Clock>,
    /// Set for dry runs: the engine sets it to each pose's planned time.
    pub virtual_clock: Option<VirtualClock>,
    pub storage: Arc<dyn Storage>,
    pub inbox: ControlInbox,
    pub pause: PauseBehavior,
    pub suspend: SuspendPolicy,
    pub observer: Option<Observer>,
    pub progress: Option<indicatif::ProgressBar>,
    pub software: Software,
    pub dry_run: bool,
    /// Worker threads for per-frame image work; results do not depend on it.
    pub threads: usize,
    /// Composes the frames of probe patterns (none: the plan has none).
    pub composer: Option<Box<dyn crate::engine::PatternComposer>>,
    /// Takes each committed pose's images (none: nothing is built from them).
    pub pose_sink: Option<Box<dyn crate::engine::PoseSink>>,
    /// The plan's first camera's calibrated noise (a capture with photon transfer in its
    /// calibration); none: the rig's simulation parameters, or the defaults.
    pub camera_noise: Option<crate::engine::accumulate::CameraNoise>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SessionOutcome {
    pub exit: ExitStatus,
    pub state: EngineState,
    pub poses_done: usize,
    pub reason: String,
}

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error(transparent)]
    Records(#[from] RecordsError),
    #[error("simulated crash (test observer)")]
    SimulatedCrash,
    #[error("{0}")]
    Internal(String),
}

/// How a pose ended.
enum PoseEnd {
    Committed,
    /// Stop, abort or halt arrived mid-pose: the pose is discarded.
    Interrupted,
    /// A suspender fired: make safe, wait, then capture the pose again.
    Suspend(DeviceError),
    /// A device fault that is not a suspender's: abort.
    Fault(String),
}

pub struct Session {
    run: RunDir,
    plan: Plan,
    rig: RigFile,
    clock: Arc<dyn Clock>,
    virtual_clock: Option<VirtualClock>,
    storage: Arc<dyn Storage>,
    inbox: ControlInbox,
    pause: PauseBehavior,
    suspend: SuspendPolicy,
    observer: Option<Observer>,
    progress: Option<indicatif::ProgressBar>,
    machine: StateMachine,
    journal: Option<Journal>,
    appends: usize,
    p: Progress,
    reason: String,
    noise: NoiseModel,
    /// The camera's dark current (calibrated, or the simulation's), for predictions.
    dark_current_electrons_per_sec: f64,
    threads: usize,
    composer: std::sync::Mutex<Option<Box<dyn crate::engine::PatternComposer>>>,
    pose_sink: Option<Box<dyn crate::engine::PoseSink>>,
    /// The rig's `[sync]` (none: frames are not checked), or why it cannot be used.
    sync: Result<Option<crate::engine::frame_sync::FrameSync>, String>,
}

type Flow<T> = Result<T, EngineError>;

impl Session {
    /// Start a new run in `setup.run` (an empty run folder) and execute it.
    pub fn start_new(setup: SessionSetup, run_name: &str) -> Flow<SessionOutcome> {
        let journal = Journal::create(&setup.run.journal_path())?;
        Session::start_with(setup, run_name, journal)
    }

    /// Start a run whose journal exists but holds no committed document (its first
    /// append was cut short by a crash, and recovery emptied it).
    pub fn start_over(setup: SessionSetup, run_name: &str) -> Flow<SessionOutcome> {
        let journal = Journal::open_append(&setup.run.journal_path())?;
        Session::start_with(setup, run_name, journal)
    }

    fn start_with(setup: SessionSetup, run_name: &str, journal: Journal) -> Flow<SessionOutcome> {
        let (mut s, devices, software, dry_run) = Session::from_setup(setup, Progress::fresh());
        s.journal = Some(journal);
        s.execute(devices, |s, infos| {
            let plan = s.plan.clone();
            let start = Document::Start(StartDoc {
                format_version: JOURNAL_FORMAT_VERSION,
                run_id: s.run.id.clone(),
                run_name: run_name.to_string(),
                dry_run,
                planned_poses: plan.totals.poses,
                planned_steps: plan.totals.steps,
                planned_frames: plan.totals.frames,
                provenance: Provenance {
                    software_version: software.version.clone(),
                    git_hash: software.git_hash.clone(),
                    rig_sha256: plan.rig_sha256.clone(),
                    calibration_sha256: plan.calibration_sha256.clone(),
                    devices: infos.to_vec(),
                },
                plan,
                wall_utc: utc_now_string(),
            });
            s.append(vec![start, descriptor_frames(), descriptor_poses(), descriptor_rejected_frames()])
        })
    }

    /// Continue a run from its committed progress (the caller has recovered it).
    pub fn resume(setup: SessionSetup, progress: Progress, reason: &str) -> Flow<SessionOutcome> {
        let journal = Journal::open_append(&setup.run.journal_path())?;
        let (mut s, devices, _, _) = Session::from_setup(setup, progress);
        s.journal = Some(journal);
        let reason = reason.to_string();
        s.execute(devices, move |s, _| s.interruption(InterruptionKind::SessionStart, &reason, None))
    }

    fn from_setup(setup: SessionSetup, p: Progress) -> (Session, DeviceSet, Software, bool) {
        let physics = setup.rig.simulation.clone().unwrap_or_else(vilcap_sim::default_physics);
        let sync = crate::engine::frame_sync::FrameSync::from_rig(&setup.rig);
        // A real camera's full well is the calibration's to measure; the simulators'
        // is the physics they run on.
        let full_well_electrons = (setup.dry_run || setup.rig.simulation.is_some()).then_some(physics.full_well_electrons);
        let (noise, dark_current_electrons_per_sec) = match setup.camera_noise {
            Some(c) => (
                NoiseModel { electrons_per_count: c.electrons_per_count, read_noise_electrons: c.read_noise_electrons, full_well_electrons: Some(c.full_well_electrons) },
                c.dark_current_electrons_per_sec,
            ),
            None => (
                NoiseModel { electrons_per_count: physics.electrons_per_count, read_noise_electrons: physics.read_noise_electrons, full_well_electrons },
                physics.dark_current_electrons_per_sec,
            ),
        };
        let s = Session {
            run: setup.run,
            plan: setup.plan,
            rig: setup.rig,
            clock: setup.clock,
            virtual_clock: setup.virtual_clock,
            storage: setup.storage,
            inbox: setup.inbox,
            pause: setup.pause,
            suspend: setup.suspend,
            observer: setup.observer,
            progress: setup.progress,
            machine: StateMachine::new(),
            journal: None,
            appends: 0,
            p,
            reason: String::new(),
            noise,
            dark_current_electrons_per_sec,
            threads: setup.threads,
            composer: std::sync::Mutex::new(setup.composer),
            pose_sink: setup.pose_sink,
            sync,
        };
        (s, setup.devices, setup.software, setup.dry_run)
    }

    fn event(&mut self, e: EngineEvent) {
        if let Err(illegal) = self.machine.apply(e) {
            // The engine's own sequencing asked for an illegal transition: a bug, but
            // never a reason to leave the rig unsafe; the state stays as it was.
            tracing::error!("{illegal}");
        }
    }

    fn observe(&mut self, o: Observation<'_>) -> Flow<()> {
        let action = match self.observer.as_mut() {
            Some(f) => f(&o),
            None => ObserverAction::Continue,
        };
        match action {
            ObserverAction::Continue => Ok(()),
            ObserverAction::Request(r) => {
                self.inbox.sender().send(r).map_err(|e| EngineError::Internal(e.to_string()))?;
                Ok(())
            }
            ObserverAction::Crash => Err(EngineError::SimulatedCrash),
        }
    }

    fn append(&mut self, docs: Vec<Document>) -> Flow<()> {
        let journal = self.journal.as_mut().ok_or_else(|| EngineError::Internal("journal not open".into()))?;
        journal.append(&docs)?;
        self.appends += 1;
        let appends = self.appends;
        self.observe(Observation::Appended { docs: &docs, appends })
    }

    fn interruption(&mut self, what: InterruptionKind, reason: &str, pose_index: Option<usize>) -> Flow<()> {
        self.append(vec![Document::Interruption(InterruptionDoc {
            what,
            reason: reason.to_string(),
            pose_index,
            wall_utc: utc_now_string(),
        })])
    }

    fn manifest(&self, state: RunState, exit: Option<ExitStatus>) -> Flow<()> {
        let m = Manifest {
            format_version: MANIFEST_FORMAT_VERSION,
            run_id: self.run.id.clone(),
            run_name: self.run.name.clone(),
            state,
            pid: Some(std::process::id()),
            sequence_source: self.plan.sequence_source.clone(),
            rig_name: self.plan.rig_name.clone(),
            poses_planned: self.plan.totals.poses,
            poses_done: self.p.committed_poses.len(),
            events_committed: self.p.next_seq.saturating_sub(1),
            exit_status: exit,
            reason: if self.reason.is_empty() { None } else { Some(self.reason.clone()) },
            updated_utc: utc_now_string(),
        };
        write_manifest(&*self.storage, &self.run, &m)?;
        Ok(())
    }

    /// The whole session: bring-up, opening records, poses, the cleanup path, closing
    /// records. Every way out after bring-up goes through `cleanup`.
    fn execute(
        mut self,
        devices: DeviceSet,
        open: impl FnOnce(&mut Session, &[vilcap_api::DeviceInfo]) -> Flow<()>,
    ) -> Flow<SessionOutcome> {
        self.event(EngineEvent::Start);
        self.inbox.watch_file(&self.run.control_path());
        // Records open before the devices come up, so a failed bring-up is a run with
        // a start and a stop that says why.
        let mut infos = vec![devices.pan_tilt.info(), devices.projector.info()];
        infos.extend(devices.cameras.iter().map(|c| c.info()));
        open(&mut self, &infos)?;
        let mut rig = match bring_up(devices, &self.clock) {
            Ok(rig) => rig,
            Err(e) => {
                self.reason = format!("bring-up failed: {e}");
                self.event(EngineEvent::Fault);
                self.event(EngineEvent::CleanupSucceeded);
                return self.close(ExitStatus::Failed);
            }
        };
        if let Err(e) = self.set_soft_limits(&mut rig) {
            self.reason = format!("soft limits: {e}");
            self.event(EngineEvent::Fault);
        }
        if self.machine.state() == EngineState::Running {
            if let Err(e) = self.measure_latency(&mut rig)? {
                self.reason = e;
                self.event(EngineEvent::Fault);
            }
        }
        if self.machine.state() == EngineState::Running {
            if let Err(e) = self.warm_up(&mut rig) {
                self.reason = format!("warming the projector up: {e}");
                self.event(EngineEvent::Fault);
            }
        }
        self.manifest(RunState::Running, None)?;
        if let Some(pb) = &self.progress {
            pb.set_length(self.plan.totals.poses as u64);
            pb.set_position(self.p.committed_poses.len() as u64);
        }
        let mut rig = Some(rig);
        let total = self.plan.totals.poses;
        let mut index = 0;
        while index < total && matches!(self.machine.state(), EngineState::Running | EngineState::Pausing) {
            if self.p.committed_poses.contains(&index) {
                index += 1;
                continue;
            }
            self.take_requests(None)?;
            if !matches!(self.machine.state(), EngineState::Running | EngineState::Pausing) {
                break;
            }
            let active = rig.as_mut().ok_or_else(|| EngineError::Internal("rig gone".into()))?;
            match self.ambient_light(active) {
                Ok(None) => {}
                Ok(Some(too_bright)) => {
                    self.suspended(active, index, too_bright)?;
                    continue;
                }
                Err(e) if e.is_link_loss() => {
                    self.suspended(active, index, e.to_string())?;
                    continue;
                }
                Err(e) => {
                    self.reason = format!("ambient light check: {e}");
                    self.event(EngineEvent::Fault);
                    break;
                }
            }
            let pose = self.pose_for(index)?;
            let active = rig.as_mut().ok_or_else(|| EngineError::Internal("rig gone".into()))?;
            match self.run_pose(active, &pose)? {
                PoseEnd::Committed => {
                    index += 1;
                    if let Some(pb) = &self.progress {
                        pb.inc(1);
                    }
                    if self.machine.state() == EngineState::Pausing && index < total {
                        self.event(EngineEvent::ReachCheckpoint);
                        let outcome = self.paused(&mut rig, index)?;
                        if let Some(outcome) = outcome {
                            return Ok(outcome);
                        }
                    }
                }
                PoseEnd::Interrupted => break,
                PoseEnd::Suspend(cause) => {
                    let active = rig.as_mut().ok_or_else(|| EngineError::Internal("rig gone".into()))?;
                    self.suspended(active, index, cause.to_string())?;
                }
                PoseEnd::Fault(message) => {
                    self.reason = message;
                    self.event(EngineEvent::Fault);
                    break;
                }
            }
        }
        if matches!(self.machine.state(), EngineState::Running | EngineState::Pausing) {
            self.reason = "every step done".into();
            self.event(EngineEvent::PlanComplete);
        }
        let rig = rig.ok_or_else(|| EngineError::Internal("rig gone".into()))?;
        self.finish(rig)
    }

    fn set_soft_limits(&self, rig: &mut ActiveRig) -> Result<(), DeviceError> {
        let soft = vilcap_sim::rig_limits(&self.rig);
        rig.pan_tilt.set_soft_limits(soft)
    }

    /// Read requests; mid-pose (`pose` given) stop/abort/halt act at once, pause waits
    /// for the checkpoint.
    fn take_requests(&mut self, pose: Option<usize>) -> Flow<()> {
        for req in self.inbox.poll() {
            let event = match req.action {
                ControlAction::Pause => EngineEvent::RequestPause,
                ControlAction::Resume => EngineEvent::Resume,
                ControlAction::Stop => EngineEvent::RequestStop,
                ControlAction::Abort => EngineEvent::RequestAbort,
                ControlAction::Halt => EngineEvent::RequestHalt,
            };
            match self.machine.apply(event) {
                Ok(_) => {
                    let kind = match req.action {
                        ControlAction::Pause => None,
                        ControlAction::Resume => None,
                        ControlAction::Stop => Some(InterruptionKind::Stop),
                        ControlAction::Abort => Some(InterruptionKind::Abort),
                        ControlAction::Halt => Some(InterruptionKind::Halt),
                    };
                    tracing::info!("{} requested: {}", req.action.name(), req.reason);
                    if let Some(kind) = kind {
                        self.reason = format!("{}: {}", req.action.name(), req.reason);
                        self.interruption(kind, &req.reason, pose)?;
                    } else if req.action == ControlAction::Pause {
                        self.reason = format!("pause: {}", req.reason);
                    }
                }
                Err(illegal) => tracing::warn!("ignored {} request ({}): {illegal}", req.action.name(), req.reason),
            }
        }
        Ok(())
    }
}

pub fn run_state(state: EngineState) -> RunState {
    match state {
        EngineState::Idle | EngineState::Running | EngineState::Finishing => RunState::Running,
        EngineState::Pausing => RunState::Pausing,
        EngineState::Paused => RunState::Paused,
        EngineState::Suspending | EngineState::Suspended => RunState::Suspended,
        EngineState::Stopping | EngineState::Aborting | EngineState::Halting => RunState::Stopping,
        EngineState::Done => RunState::Done,
        EngineState::Stopped => RunState::Stopped,
        EngineState::Halted => RunState::Halted,
        EngineState::Failed => RunState::Failed,
        EngineState::Broken => RunState::Broken,
    }
}

pub fn initial_pan_tilt(p: &Progress) -> PanTiltPosition {
    p.last_pan_tilt.unwrap_or(PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 })
}
