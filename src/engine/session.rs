//! One session of a run: from bring-up to the cleanup path, executing the plan's
//! poses in order. A run may take several sessions (pause → exit → resume, stop →
//! resume, crash → recover → resume); each continues from the last committed pose.
//!
//! A pose is the unit of work and of commit: its frames are written as it goes (files
//! no committed event names are orphans, removed by recovery), and its events go into
//! the journal in one batch with its checkpoint. Interrupting a pose discards it.

use crate::engine::accumulate::{NoiseModel, PoseAccumulator};
use crate::engine::chooser::choose;
use crate::engine::control::{ControlAction, ControlInbox, ControlRequest};
use crate::engine::devices::{bring_up, cleanup, wait_for_motion, ActiveRig, CleanupOptions, DeviceSet};
use crate::engine::replay::Progress;
use crate::engine::state::{EngineEvent, EngineState, StateMachine};
use crate::rig_state::{ApproachDirection, RigStateStore};
use crate::plan::{approach_secs, expand_pose, pose_body_secs, MovePurpose, Plan, PlannedPose, Segment, Step, View};
use crate::records::{
    samples_sha256, utc_now_string, write_frame_exr, write_manifest, write_pose_result_exr, CheckpointDoc, ChoiceDoc,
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
    threads: usize,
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
            s.append(vec![start, descriptor_frames(), descriptor_poses()])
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
            noise: NoiseModel {
                electrons_per_count: physics.electrons_per_count,
                read_noise_electrons: physics.read_noise_electrons,
            },
            threads: setup.threads,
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

    /// The pose at `index`: fixed from the plan, or an adaptive one chosen now (or
    /// replayed from the journal).
    fn pose_for(&mut self, index: usize) -> Flow<PlannedPose> {
        let mut base = 0usize;
        let mut previous: Option<(View, ClockTime)> = None;
        for segment in &self.plan.segments {
            match segment {
                Segment::Fixed { poses } => {
                    if let Some(p) = poses.iter().find(|p| p.index == index) {
                        return Ok(p.clone());
                    }
                    base += poses.len();
                    if let Some(last) = poses.last() {
                        previous = Some((last.view, last.start));
                    }
                }
                Segment::Adaptive { count, candidates, chooser } => {
                    if index < base + count {
                        let choice = match self.p.choices.get(&index) {
                            Some(c) => c.clone(),
                            None => {
                                let used: Vec<usize> = (base..index)
                                    .filter_map(|i| self.p.choices.get(&i).map(|c| c.candidate_index))
                                    .collect();
                                let captured: Vec<View> = (0..index).filter_map(|i| self.view_of(i)).collect();
                                let pick = choose(*chooser, candidates, &used, &captured)
                                    .ok_or_else(|| EngineError::Internal(format!("no candidate left for pose {index}")))?;
                                let view = candidates[pick];
                                let (prev_view, prev_start) = self.previous_pose(index).unwrap_or((
                                    self.park_view(),
                                    ClockTime::ZERO,
                                ));
                                let prev_end = if index == 0 {
                                    ClockTime::ZERO
                                } else {
                                    prev_start.plus_secs(pose_body_secs(&self.plan.template, &self.plan.patterns, prev_view))
                                };
                                let start = prev_end.plus_secs(approach_secs(&self.plan.template, prev_view, view));
                                let c = ChoiceDoc { pose_index: index, candidate_index: pick, view, planned_start: start };
                                self.append(vec![Document::Choice(c.clone())])?;
                                self.p.choices.insert(index, c.clone());
                                c
                            }
                        };
                        return Ok(expand_pose(&self.plan.template, &self.plan.patterns, index, choice.view, choice.planned_start));
                    }
                    base += count;
                    let _ = previous;
                }
            }
        }
        Err(EngineError::Internal(format!("pose {index} is not in the plan")))
    }

    fn view_of(&self, index: usize) -> Option<View> {
        self.pose_view_and_start(index).map(|(v, _)| v)
    }

    fn previous_pose(&self, index: usize) -> Option<(View, ClockTime)> {
        index.checked_sub(1).and_then(|i| self.pose_view_and_start(i))
    }

    fn pose_view_and_start(&self, index: usize) -> Option<(View, ClockTime)> {
        for segment in &self.plan.segments {
            if let Segment::Fixed { poses } = segment {
                if let Some(p) = poses.iter().find(|p| p.index == index) {
                    return Some((p.view, p.start));
                }
            }
        }
        self.p.choices.get(&index).map(|c| (c.view, c.planned_start))
    }

    fn park_view(&self) -> View {
        let pt = &self.rig.pan_tilt;
        View {
            pan_rad: pt.park_pan_deg.unwrap_or(0.0).to_radians(),
            tilt_rad: pt.park_tilt_deg.unwrap_or(0.0).to_radians(),
        }
    }

    fn run_pose(&mut self, rig: &mut ActiveRig, pose: &PlannedPose) -> Flow<PoseEnd> {
        let mut accumulators: BTreeMap<String, PoseAccumulator> = BTreeMap::new();
        let mut events: Vec<EventDoc> = Vec::new();
        let mut shown: Option<(usize, u64)> = None;
        for (step_index, step) in pose.steps.iter().enumerate() {
            match self.run_step(rig, pose, step, &mut shown, &mut accumulators, &mut events) {
                Ok(()) => {}
                Err(StepError::Engine(e)) => return Err(e),
                Err(StepError::Device(e)) if e.is_link_loss() || e.cause() == "device-reported" => {
                    return Ok(PoseEnd::Suspend(e))
                }
                Err(StepError::Device(e)) => return Ok(PoseEnd::Fault(format!("pose {}: {e}", pose.index))),
                Err(StepError::Data(m)) => return Ok(PoseEnd::Fault(format!("pose {}: {m}", pose.index))),
            }
            if matches!(step, Step::Grab { .. }) {
                crate::crash::point("engine.mid-pose");
            }
            self.observe(Observation::StepDone { pose: pose.index, step: step_index })?;
            self.take_requests(Some(pose.index))?;
            if !matches!(self.machine.state(), EngineState::Running | EngineState::Pausing) {
                tracing::warn!("pose {} interrupted after step {step_index}; its partial work is discarded", pose.index);
                return Ok(PoseEnd::Interrupted);
            }
            if matches!(step, Step::Checkpoint) {
                return self.commit(rig, pose, accumulators, events);
            }
        }
        Err(EngineError::Internal(format!("pose {} has no checkpoint step", pose.index)))
    }

    fn run_step(
        &mut self,
        rig: &mut ActiveRig,
        pose: &PlannedPose,
        step: &Step,
        shown: &mut Option<(usize, u64)>,
        accumulators: &mut BTreeMap<String, PoseAccumulator>,
        events: &mut Vec<EventDoc>,
    ) -> Result<(), StepError> {
        match step {
            Step::Move { pan_rad, tilt_rad, speed_rad_per_sec, accel_rad_per_sec2, purpose } => {
                let cmd = MoveCommand {
                    pan_rad: *pan_rad,
                    tilt_rad: *tilt_rad,
                    speed_rad_per_sec: *speed_rad_per_sec,
                    accel_rad_per_sec2: *accel_rad_per_sec2,
                };
                let from = rig.pan_tilt.position()?;
                rig.pan_tilt.start_move(&cmd)?;
                let planned = move_duration_secs(from, &cmd);
                wait_for_motion(&**rig.pan_tilt, &self.clock, planned, planned * 2.0 + 5.0)?;
                if *purpose == MovePurpose::Approach {
                    // From here on the pose runs on its planned time, whatever the
                    // approach took: a resumed pose replays the uninterrupted one.
                    if let Some(vc) = &self.virtual_clock {
                        vc.set_time(pose.start).map_err(|e| StepError::Data(e.to_string()))?;
                    }
                }
            }
            Step::Settle { secs } => self.clock.sleep_secs(*secs),
            Step::ShowPattern { pattern, frame_code } => {
                let frame = self.projector_frame(*pattern, *frame_code, rig.projector.resolution())?;
                let presented = rig.projector.show(&frame)?;
                if presented.frame_code != Some(*frame_code) {
                    return Err(StepError::Data(format!(
                        "projector presented {:?}, expected frame code {frame_code}",
                        presented.frame_code
                    )));
                }
                *shown = Some((*pattern, *frame_code));
            }
            Step::Expose { camera, exposure_secs, gain_db } => {
                let cam = camera_mut(rig, camera)?;
                let settings = cam.settings();
                if settings.exposure_secs != *exposure_secs {
                    cam.set_exposure_secs(*exposure_secs)?;
                }
                if settings.gain_db != *gain_db {
                    cam.set_gain_db(*gain_db)?;
                }
            }
            Step::Grab { camera, pattern } => {
                let (shown_pattern, frame_code) = shown.ok_or_else(|| StepError::Data("grab before any pattern".into()))?;
                if shown_pattern != *pattern {
                    return Err(StepError::Data(format!("grab for pattern {pattern} while pattern {shown_pattern} is shown")));
                }
                let position = rig.pan_tilt.position()?;
                let timeout = self.plan.template.grab_timeout_secs;
                let frame = camera_mut(rig, camera)?.grab(timeout)?;
                let weight = self.plan.patterns[*pattern].weight;
                let acc = accumulators
                    .entry(camera.clone())
                    .or_insert_with(|| PoseAccumulator::new(frame.meta.width, frame.meta.height, self.threads));
                acc.add(&frame, weight, self.noise).map_err(StepError::Data)?;
                let saturation = frame.saturation_counts();
                let saturated_pixels = frame.samples.iter().filter(|z| **z >= saturation).count() as u64;
                let file = if self.plan.keep_raw_frames {
                    let rel = self.run.frame_rel_path(pose.index, camera, *pattern);
                    let path = self.run.abs(&rel);
                    if let Some(parent) = path.parent() {
                        std::fs::create_dir_all(parent).map_err(|e| StepError::Engine(RecordsError::Io { path: parent.to_path_buf(), op: "create frame folder", source: e }.into()))?;
                    }
                    write_frame_exr(&*self.storage, &path, &frame).map_err(|e| StepError::Engine(e.into()))?;
                    Some(rel)
                } else {
                    None
                };
                events.push(EventDoc {
                    stream: "frames".into(),
                    seq_num: self.p.next_seq + events.len() as u64,
                    pose_index: pose.index,
                    data: EventData::Frame {
                        camera: camera.clone(),
                        pattern: *pattern,
                        frame_code,
                        exposure_secs: frame.meta.exposure_secs,
                        gain_db: frame.meta.gain_db,
                        bit_depth: frame.meta.bit_depth,
                        pedestal_counts: frame.meta.pedestal_counts,
                        exposure_start: frame.meta.exposure_start,
                        pan_rad: position.pan_rad,
                        tilt_rad: position.tilt_rad,
                        file,
                        samples_sha256: samples_sha256(&frame.samples),
                        saturated_pixels,
                    },
                    timestamps: EventTimestamps {
                        wall_utc: utc_now_string(),
                        device_sequence_number: Some(frame.meta.sequence_number),
                        device_timestamp_secs: frame.meta.device_timestamp_secs,
                        clock: frame.meta.received,
                    },
                });
            }
            Step::Checkpoint => {}
        }
        Ok(())
    }

    fn projector_frame(&self, pattern: usize, frame_code: u64, (width, height): (u32, u32)) -> Result<ProjectorFrame, StepError> {
        let p = self.plan.patterns.get(pattern).ok_or_else(|| StepError::Data(format!("no pattern {pattern}")))?;
        let content = match &p.image_file {
            None => FrameContent::Uniform(p.drive_rgb),
            Some(file) => FrameContent::Pixels(load_pattern_image(file, p.drive_rgb, width, height).map_err(StepError::Data)?),
        };
        Ok(ProjectorFrame { frame_code, width, height, content })
    }

    /// Write the pose's results and commit its events with its checkpoint, in one
    /// journal append.
    fn commit(
        &mut self,
        rig: &mut ActiveRig,
        pose: &PlannedPose,
        accumulators: BTreeMap<String, PoseAccumulator>,
        mut events: Vec<EventDoc>,
    ) -> Flow<PoseEnd> {
        for (camera, acc) in accumulators {
            let result = acc.finish();
            let rel = self.run.pose_result_rel_path(pose.index, &camera);
            let sha = write_pose_result_exr(
                &*self.storage,
                &self.run.abs(&rel),
                result.width,
                result.height,
                &result.value,
                &result.valid,
                &result.variance,
            )?;
            events.push(EventDoc {
                stream: "poses".into(),
                seq_num: self.p.next_seq + events.len() as u64,
                pose_index: pose.index,
                data: EventData::PoseResult {
                    camera: camera.clone(),
                    file: rel,
                    width: result.width,
                    height: result.height,
                    valid_pixels: result.valid_pixels,
                    mean_value: result.mean_value,
                    pixels_sha256: sha,
                },
                timestamps: EventTimestamps {
                    wall_utc: utc_now_string(),
                    device_sequence_number: None,
                    device_timestamp_secs: None,
                    clock: self.clock.now(),
                },
            });
        }
        let pan_tilt = match rig.pan_tilt.position() {
            Ok(p) => p,
            Err(e) => return Ok(PoseEnd::Suspend(e)),
        };
        let next_seq = self.p.next_seq + events.len() as u64;
        let planned_end = pose.start.plus_secs(pose_body_secs(&self.plan.template, &self.plan.patterns, pose.view));
        let mut docs: Vec<Document> = Vec::with_capacity(events.len() + 1);
        for e in &events {
            *self.p.events_per_stream.entry(e.stream.clone()).or_insert(0) += 1;
        }
        docs.extend(events.into_iter().map(Document::Event));
        docs.push(Document::Checkpoint(CheckpointDoc {
            pose_index: pose.index,
            view: pose.view,
            next_seq_num: next_seq,
            planned_end,
            pan_tilt,
        }));
        crate::crash::point("engine.before-commit");
        self.append(docs)?;
        self.p.next_seq = next_seq;
        self.p.committed_poses.insert(pose.index);
        self.p.last_pan_tilt = Some(pan_tilt);
        self.remember(pan_tilt, ApproachDirection::FromBelow);
        crate::crash::point("engine.after-commit");
        self.manifest(run_state(self.machine.state()), None)?;
        Ok(PoseEnd::Committed)
    }

    /// At a checkpoint with a pause pending. Returns an outcome when the session ends
    /// here (paused, exiting), `None` when it goes on.
    fn paused(&mut self, rig: &mut Option<ActiveRig>, next_pose: usize) -> Flow<Option<SessionOutcome>> {
        let reason = self.reason.clone();
        self.interruption(InterruptionKind::Pause, &reason, Some(next_pose))?;
        self.manifest(RunState::Paused, None)?;
        if let Some(active) = rig.as_mut() {
            // A paused rig emits no light.
            if let Err(e) = active.projector.blank() {
                tracing::error!("blanking the projector for the pause: {e}");
            }
        }
        match self.pause {
            PauseBehavior::Exit => {
                let active = rig.take().ok_or_else(|| EngineError::Internal("rig gone".into()))?;
                let cleaned = cleanup(active, &CleanupOptions { park: None, torque_after: self.rig.pan_tilt.torque_after_run }, &self.clock);
                if let Err(e) = cleaned {
                    self.reason = format!("cleanup on pause failed: {e}");
                    self.event(EngineEvent::RequestStop);
                    self.event(EngineEvent::CleanupFailed);
                    return self.close(ExitStatus::Broken).map(Some);
                }
                tracing::info!("paused; `vilcap resume {}` continues", self.run.path.display());
                self.close(ExitStatus::Paused).map(Some)
            }
            PauseBehavior::WaitForResume => {
                eprintln!("paused; run `vilcap resume {}` in another terminal to continue", self.run.path.display());
                while self.machine.state() == EngineState::Paused {
                    std::thread::sleep(std::time::Duration::from_millis(100));
                    self.take_requests(None)?;
                }
                if self.machine.state() == EngineState::Running {
                    self.interruption(InterruptionKind::Resume, "resumed from another terminal", Some(next_pose))?;
                    self.manifest(RunState::Running, None)?;
                }
                Ok(None)
            }
        }
    }

    /// Make safe, then wait for the condition to clear for `clear_for_secs`; the pose is
    /// captured again from its start.
    fn suspended(&mut self, rig: &mut ActiveRig, pose: usize, cause: String) -> Flow<()> {
        self.event(EngineEvent::Suspend);
        tracing::warn!("suspending at pose {pose}: {cause}");
        self.interruption(InterruptionKind::Suspend, &cause, Some(pose))?;
        let _ = rig.projector.blank();
        let _ = rig.pan_tilt.halt();
        self.event(EngineEvent::SuspendComplete);
        self.manifest(RunState::Suspended, None)?;
        let started = self.clock.now();
        let mut clear_since: Option<ClockTime> = None;
        let mut checks = 0usize;
        loop {
            self.clock.sleep_secs(self.suspend.poll_secs);
            checks += 1;
            let clear = rig.pan_tilt.position().is_ok()
                && rig.pan_tilt.motion_status().map(|s| !matches!(s, vilcap_api::MotionStatus::Fault { .. })).unwrap_or(false)
                && rig.cameras.iter().all(|c| c.settings().exposure_secs > 0.0 && probe_camera(c))
                && matches!(self.ambient_light(rig), Ok(None));
            self.observe(Observation::SuspendCheck { pose, checks, clear })?;
            self.take_requests(Some(pose))?;
            if self.machine.state() != EngineState::Suspended {
                return Ok(());
            }
            let now = self.clock.now();
            if clear {
                let since = *clear_since.get_or_insert(now);
                if now.secs_since(since) >= self.suspend.clear_for_secs {
                    self.event(EngineEvent::ConditionCleared);
                    self.interruption(InterruptionKind::Unsuspend, "condition cleared", Some(pose))?;
                    self.manifest(RunState::Running, None)?;
                    return Ok(());
                }
            } else {
                clear_since = None;
            }
            if now.secs_since(started) > self.suspend.give_up_after_secs {
                self.reason = format!("suspended longer than {} s: {cause}", self.suspend.give_up_after_secs);
                self.event(EngineEvent::Fault);
                return Ok(());
            }
        }
    }

    /// The ambient-light suspender: with the projector blank, does any camera see more
    /// than the rig allows? `Some(reason)` when it does. Runs before a pose's approach,
    /// outside the pose's planned timeline, so it does not change what the pose records.
    fn ambient_light(&self, rig: &mut ActiveRig) -> Result<Option<String>, DeviceError> {
        let Some(spec) = self.rig.suspenders.clone() else { return Ok(None) };
        rig.projector.blank()?;
        for cam in rig.cameras.iter_mut() {
            let before = cam.settings().exposure_secs;
            cam.set_exposure_secs(spec.ambient_check_exposure_secs)?;
            let frame = cam.grab(self.plan.template.grab_timeout_secs)?;
            cam.set_exposure_secs(before)?;
            let n = frame.samples.len().max(1) as f64;
            let mean_counts = frame.samples.iter().map(|z| *z as f64).sum::<f64>() / n - frame.meta.pedestal_counts;
            let rate = mean_counts / frame.meta.exposure_secs;
            if rate > spec.ambient_max_counts_per_sec {
                return Ok(Some(format!(
                    "ambient light: camera {} sees {rate:.0} counts/s with the screen dark (limit {})",
                    frame.meta.camera, spec.ambient_max_counts_per_sec
                )));
            }
        }
        Ok(None)
    }

    /// The cleanup path and the closing records.
    fn finish(mut self, mut rig: ActiveRig) -> Flow<SessionOutcome> {
        let state = self.machine.state();
        let park = match state {
            EngineState::Halting => None,
            _ => self.park_command(),
        };
        // Where the unit will be left: parked, or wherever the halt stops it.
        let left_at = match &park {
            Some(p) => Ok(PanTiltPosition { pan_rad: p.pan_rad, tilt_rad: p.tilt_rad }),
            None => rig.pan_tilt.halt().and_then(|()| rig.pan_tilt.position()),
        };
        let opts = CleanupOptions { park, torque_after: self.rig.pan_tilt.torque_after_run };
        let cleaned = cleanup(rig, &opts, &self.clock);
        if let Ok(position) = left_at {
            self.remember(position, ApproachDirection::Unknown);
        }
        match cleaned {
            Ok(_) => self.event(EngineEvent::CleanupSucceeded),
            Err(e) => {
                self.reason = format!("{}; {e}", self.reason);
                self.event(EngineEvent::CleanupFailed);
            }
        }
        let exit = match self.machine.state() {
            EngineState::Done => ExitStatus::Done,
            EngineState::Stopped => ExitStatus::Stopped,
            EngineState::Halted => ExitStatus::Halted,
            EngineState::Failed => ExitStatus::Failed,
            _ => ExitStatus::Broken,
        };
        self.close(exit)
    }

    /// Record where the unit is, for the next session on this rig. Not captured data:
    /// a failure is logged as an error and the capture goes on.
    fn remember(&self, position: PanTiltPosition, approach: ApproachDirection) {
        let Some(root) = self.run.path.parent() else { return };
        let store = RigStateStore::new(root, &self.plan.rig_name);
        if let Err(e) = store.save(&*self.storage, &self.plan.rig_name, &self.run.id, position, approach) {
            tracing::error!("cannot remember where the pan/tilt is: {e}");
        }
    }

    fn park_command(&self) -> Option<MoveCommand> {
        let pt = &self.rig.pan_tilt;
        Some(MoveCommand {
            pan_rad: pt.park_pan_deg?.to_radians(),
            tilt_rad: pt.park_tilt_deg?.to_radians(),
            speed_rad_per_sec: self.plan.template.speed_rad_per_sec,
            accel_rad_per_sec2: self.plan.template.accel_rad_per_sec2,
        })
    }

    fn close(&mut self, exit: ExitStatus) -> Flow<SessionOutcome> {
        let stop = Document::Stop(StopDoc {
            exit_status: exit,
            reason: self.reason.clone(),
            poses_done: self.p.committed_poses.len(),
            events_per_stream: self.p.events_per_stream.clone(),
            wall_utc: utc_now_string(),
        });
        if self.journal.is_some() {
            self.append(vec![stop])?;
        }
        self.manifest(run_state(self.machine.state()), Some(exit))?;
        if let Some(pb) = &self.progress {
            pb.finish_and_clear();
        }
        Ok(SessionOutcome { exit, state: self.machine.state(), poses_done: self.p.committed_poses.len(), reason: self.reason.clone() })
    }
}

fn probe_camera(c: &vilcap_api::Active<Box<dyn vilcap_api::Camera>>) -> bool {
    c.check_link().is_ok()
}

enum StepError {
    Device(DeviceError),
    Engine(EngineError),
    Data(String),
}

impl From<DeviceError> for StepError {
    fn from(e: DeviceError) -> Self {
        StepError::Device(e)
    }
}

fn camera_mut<'a>(rig: &'a mut ActiveRig, name: &str) -> Result<&'a mut vilcap_api::Active<Box<dyn vilcap_api::Camera>>, StepError> {
    rig.cameras
        .iter_mut()
        .find(|c| c.info().name == name)
        .ok_or_else(|| StepError::Data(format!("no camera named {name}")))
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

/// A PNG pattern as drive values, scaled per primary, resized to the projector by
/// nearest neighbour (patterns are drawn at the projector's size; anything else is a
/// preview).
fn load_pattern_image(path: &str, scale: [f32; 3], width: u32, height: u32) -> Result<Arc<[f32]>, String> {
    let img = image::open(path).map_err(|e| format!("pattern image {path}: {e}"))?.to_rgb32f();
    let (w, h) = img.dimensions();
    let mut out = Vec::with_capacity((width * height * 3) as usize);
    for y in 0..height {
        for x in 0..width {
            let px = img.get_pixel(x * w / width, y * h / height);
            for c in 0..3 {
                out.push((px[c] * scale[c]).clamp(0.0, 1.0));
            }
        }
    }
    Ok(out.into())
}

fn field(name: &str, dtype: &str, units: &str) -> FieldDescriptor {
    FieldDescriptor { name: name.into(), dtype: dtype.into(), units: units.into() }
}

fn descriptor_frames() -> Document {
    Document::Descriptor(DescriptorDoc {
        stream: "frames".into(),
        fields: vec![
            field("camera", "string", "none"),
            field("pattern", "integer", "none"),
            field("frame_code", "integer", "none"),
            field("exposure_secs", "number", "secs"),
            field("gain_db", "number", "db"),
            field("bit_depth", "integer", "bits"),
            field("pedestal_counts", "number", "counts"),
            field("exposure_start", "integer", "nanos"),
            field("pan_rad", "number", "rad"),
            field("tilt_rad", "number", "rad"),
            field("file", "file", "counts"),
            field("samples_sha256", "string", "none"),
            field("saturated_pixels", "integer", "pixels"),
        ],
    })
}

fn descriptor_poses() -> Document {
    Document::Descriptor(DescriptorDoc {
        stream: "poses".into(),
        fields: vec![
            field("camera", "string", "none"),
            field("file", "file", "counts_per_sec"),
            field("width", "integer", "px"),
            field("height", "integer", "px"),
            field("valid_pixels", "integer", "pixels"),
            field("mean_value", "number", "counts_per_sec"),
            field("pixels_sha256", "string", "none"),
        ],
    })
}

pub fn initial_pan_tilt(p: &Progress) -> PanTiltPosition {
    p.last_pan_tilt.unwrap_or(PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 })
}
