//! Putting a session together: the run folder, its lock, the devices the rig names
//! (every one simulated in a dry run), the clock, and the recovery a resume needs.
//! The CLI, the tests and the benchmarks all start runs through here.

pub use crate::engine::replay::DrySimulator;
use crate::engine::replay::{read_plan_file, replay, PlanFile, ReplayError, PLAN_FILE, PLAN_FILE_FORMAT_VERSION};
use crate::engine::session::initial_pan_tilt;
use crate::engine::{
    ControlInbox, DeviceSet, EngineError, Observer, PauseBehavior, Session, SessionOutcome, SessionSetup, Software,
    SuspendPolicy,
};
use crate::plan::Plan;
use crate::records::{
    read_manifest, recover, write_atomic, write_manifest, ExitStatus, RealStorage, RecordsError, RecoverReport, RunDir,
    RunState, Storage,
};
use std::fs::File;
use std::path::Path;
use std::sync::Arc;
use vilcap_api::{Clock, PanTiltPosition, VirtualClock, WallClock, WireLog};
use vilcap_scene::rig::RigFile;
use vilcap_scene::world::World;
use vilcap_scene::{ContentHash, LoadedRig};
use vilcap_sim::{build_sim_rig, SimHandles};

pub const RIG_COPY: &str = "rig.toml";
/// Device traffic of a capture, appended by every session.
pub const WIRE_LOG: &str = "wire.log";

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Records(#[from] RecordsError),
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error(transparent)]
    Replay(#[from] ReplayError),
    #[error("{0}")]
    Rig(String),
    #[error("{run}: another vilcap process is running this run (its lock {lock} is held)")]
    Busy { run: String, lock: String },
    #[error("{run}: the run is complete (done); there is nothing to resume")]
    Complete { run: String },
}

/// Called once with the simulated devices' handles (tests inject faults through it).
pub type SimDevicesHook = Box<dyn FnOnce(&SimHandles) + Send>;

/// Everything about a session that is not the plan or the rig.
pub struct RunOptions {
    pub pause: PauseBehavior,
    pub suspend: SuspendPolicy,
    pub observer: Option<Observer>,
    pub progress: Option<indicatif::ProgressBar>,
    pub inbox: ControlInbox,
    pub storage: Arc<dyn Storage>,
    /// Worker threads for image work (results are the same for any count).
    pub threads: usize,
    /// Called with the simulated devices' handles before the session starts (tests
    /// inject faults through it; a real rig has none).
    pub on_sim_devices: Option<SimDevicesHook>,
    /// Which simulator a new dry run uses; `None`: the twin when the rig has a
    /// `[world]`, else the plain simulators. A resumed run uses the one its
    /// `plan.json` recorded, whatever this says.
    pub dry_simulator: Option<DrySimulator>,
    /// How the twin renders (its dry-run preset by default).
    pub twin_render: crate::twin_world::TwinRenderOptions,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            pause: PauseBehavior::Exit,
            suspend: SuspendPolicy::default(),
            observer: None,
            progress: None,
            inbox: ControlInbox::new(),
            storage: Arc::new(RealStorage),
            threads: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
            on_sim_devices: None,
            dry_simulator: None,
            twin_render: crate::twin_world::TwinRenderOptions::dry_run(),
        }
    }
}

pub struct RunResult {
    pub run: RunDir,
    pub outcome: SessionOutcome,
    /// The simulated devices' handles (dry runs), for checking the rig's state.
    pub sim: Option<SimHandles>,
    /// Clock time the session took (virtual in a dry run).
    pub clock_secs: f64,
    /// The simulator a dry run ran on (`None` for a capture).
    pub simulator: Option<DrySimulator>,
}

pub fn software() -> Software {
    Software { version: env!("CARGO_PKG_VERSION").to_string(), git_hash: env!("VILCAP_GIT_HASH").to_string() }
}

/// Hold the run's lock for the session: `vilcap pause RUN` and friends look at it to
/// tell a live run from a dead one.
pub fn lock_run(run: &RunDir) -> Result<File, RunError> {
    let path = run.lock_path();
    let file = File::options().create(true).truncate(false).write(true).open(&path).map_err(|e| RecordsError::io(&path, "open lock", e))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => {
            Err(RunError::Busy { run: run.path.display().to_string(), lock: path.display().to_string() })
        }
        Err(std::fs::TryLockError::Error(e)) => Err(RecordsError::io(&path, "lock", e).into()),
    }
}

/// Whether a live process holds the run's lock.
pub fn is_live(run: &RunDir) -> bool {
    match File::options().write(true).open(run.lock_path()) {
        Ok(f) => matches!(f.try_lock(), Err(std::fs::TryLockError::WouldBlock)),
        Err(_) => false,
    }
}

struct Devices {
    set: DeviceSet,
    sim: Option<SimHandles>,
    clock: Arc<dyn Clock>,
    virtual_clock: Option<VirtualClock>,
    composer: Option<Box<dyn crate::engine::PatternComposer>>,
    pose_sink: Option<Box<dyn crate::engine::PoseSink>>,
    /// A capture's calibrated camera noise (`probe_frames::capture_camera_noise`).
    camera_noise: Option<crate::engine::accumulate::CameraNoise>,
}

/// What a dry run simulates: which simulator, and for the twin the rig's resolved
/// world and how to render it.
struct DryRunSim<'a> {
    simulator: DrySimulator,
    world: Option<&'a World>,
    twin_render: &'a crate::twin_world::TwinRenderOptions,
    threads: usize,
    /// The plan's probe, when its patterns show one.
    probe: Option<&'a crate::plan::PlanProbe>,
    /// The plan (its directions poses' masks).
    plan: &'a Plan,
    /// The run whose committed poses stream into an SLF (twin runs of a session only).
    slf_run: Option<&'a RunDir>,
}

/// The devices a rig names. A dry run simulates every one on a virtual clock (plain,
/// or the twin rendering the rig's world); a real capture builds each from its driver
/// (`real_devices`) on the wall clock.
fn devices_for(rig: &RigFile, dry: Option<&DryRunSim<'_>>, seed: u64, initial: PanTiltPosition, wire_log: Option<&Path>) -> Result<Devices, RunError> {
    if let Some(dry) = dry {
        let vc = VirtualClock::new();
        let clock: Arc<dyn Clock> = Arc::new(vc.clone());
        let sim = match dry.simulator {
            DrySimulator::Plain => build_sim_rig(rig, seed, initial, clock.clone()),
            DrySimulator::Twin => {
                let world = dry.world.ok_or_else(|| RunError::Rig(crate::twin_world::TwinWorldError::NoWorld { rig: rig.name.clone() }.to_string()))?;
                let twin = crate::twin_world::twin_world(rig, world, dry.twin_render, dry.threads).map_err(RunError::Rig)?;
                let (sim, _twin_handles) = crate::twin_devices::build_twin_rig(rig, seed, initial, clock.clone(), &twin, dry.threads).map_err(|e| RunError::Rig(format!("rig {}: {e}", rig.name)))?;
                sim
            }
        };
        // Probe frames are composed from the twin's true calibration of the rig's
        // [world], whichever simulator shows them (the plain camera sees their mean).
        let composer = match dry.probe {
            Some(probe) => {
                let world = dry.world.ok_or_else(|| {
                    RunError::Rig(format!("rig {}: the plan shows a light probe, which needs a screen calibration; this rig has neither one nor a [world] to take it from", rig.name))
                })?;
                let mut frames = crate::probe_frames::twin_probe_frames(rig, world, probe, crate::probe_frames::plan_regions(dry.plan)).map_err(|e| RunError::Rig(format!("rig {}: composing the probe: {e}", rig.name)))?;
                // A directions pose shows its window's projector mask.
                let masks = crate::plan::directions::direction_masks(dry.plan, rig, world).map_err(|e| RunError::Rig(format!("rig {}: the directions' masks: {e}", rig.name)))?;
                frames.set_view_masks(masks).map_err(|e| RunError::Rig(format!("rig {}: the directions' masks: {e}", rig.name)))?;
                match &frames.cpu_reason {
                    None => tracing::info!("probe frames composed by shaders/compose.wgsl"),
                    Some(why) => tracing::warn!("probe frames composed by the CPU reference of shaders/compose.wgsl (no GPU: {why})"),
                }
                Some(Box::new(frames) as Box<dyn crate::engine::PatternComposer>)
            }
            None => None,
        };
        // The twin's runs leave an SLF of their pose images in the run folder.
        let pose_sink = match (dry.simulator, dry.world, dry.slf_run) {
            (DrySimulator::Twin, Some(world), Some(run)) => {
                let stream = crate::slf_stream::SlfStream::for_twin(rig, world, run).map_err(|e| RunError::Rig(format!("rig {}: the SLF of the run: {e}", rig.name)))?;
                Some(Box::new(stream) as Box<dyn crate::engine::PoseSink>)
            }
            _ => None,
        };
        return Ok(Devices {
            set: DeviceSet { pan_tilt: sim.pan_tilt, projector: sim.projector, cameras: sim.cameras },
            sim: Some(sim.handles),
            clock,
            virtual_clock: Some(vc),
            composer,
            pose_sink,
            camera_noise: None,
        });
    }
    // A capture runs on the wall clock, with every device's traffic in the run's wire log.
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let wire = match wire_log {
        Some(path) => {
            let file = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| RecordsError::io(path, "open wire log", e))?;
            WireLog::to_writer(Box::new(file))
        }
        None => WireLog::disabled(),
    };
    let d = crate::real_devices::build(rig, seed, initial, clock.clone(), wire).map_err(|e| RunError::Rig(format!("rig {}: {e}", rig.name)))?;
    Ok(Devices {
        set: DeviceSet { pan_tilt: d.pan_tilt, projector: d.projector, cameras: d.cameras },
        sim: d.sim,
        clock,
        virtual_clock: None,
        composer: None,
        pose_sink: None,
        camera_noise: None,
    })
}

/// Start a new run of `plan` on `rig` in a new folder under `runs_root`.
pub fn start_run(plan: &Plan, rig: &LoadedRig, runs_root: &Path, dry_run: bool, opts: RunOptions) -> Result<RunResult, RunError> {
    let run = RunDir::create(runs_root, &plan.sequence_name)?;
    start_run_in(run, plan, rig, dry_run, opts)
}

/// Start a new run in an existing, empty run folder (the CLI creates it first so the
/// log can go there from the start).
pub fn start_run_in(run: RunDir, plan: &Plan, rig: &LoadedRig, dry_run: bool, opts: RunOptions) -> Result<RunResult, RunError> {
    let _lock = lock_run(&run)?;
    let simulator = match opts.dry_simulator {
        Some(s) => s,
        None if rig.world.is_some() => DrySimulator::Twin,
        None => DrySimulator::Plain,
    };
    if dry_run && simulator == DrySimulator::Twin && rig.world.is_none() {
        return Err(RunError::Rig(crate::twin_world::TwinWorldError::NoWorld { rig: rig.rig.name.clone() }.to_string()));
    }
    // The plan first: from the moment it is on disk the folder is a run that
    // `recover` and `resume` can finish, whatever happens next.
    let plan_file = PlanFile {
        format_version: PLAN_FILE_FORMAT_VERSION,
        dry_run,
        dry_simulator: simulator,
        rig_folder: rig.folder.clone(),
        plan: plan.clone(),
    };
    let plan_json = serde_json::to_vec_pretty(&plan_file).map_err(|e| RunError::Rig(format!("serialising the plan: {e}")))?;
    write_atomic(&*opts.storage, &run.abs(PLAN_FILE), &plan_json)?;
    write_atomic(&*opts.storage, &run.abs(RIG_COPY), rig.text.as_bytes())?;
    // A simulated unit starts where this rig's unit was left (a real one reports it).
    let runs_root = run.path.parent().unwrap_or(Path::new("."));
    let initial = match crate::rig_state::RigStateStore::new(runs_root, &rig.rig.name).load()? {
        Some(state) => state.pan_tilt,
        None => park_position(&rig.rig),
    };
    // A capture composes its probe frames from the rig's calibration file, before
    // anything moves (a missing table stops it here, naming the file and the table).
    let capture_composer = capture_composer(&rig.rig, rig.folder.as_deref(), plan, dry_run)?;
    let dry = DryRunSim { simulator, world: rig.world.as_ref(), twin_render: &opts.twin_render, threads: opts.threads, probe: plan.probe.as_ref(), plan, slf_run: Some(&run) };
    let mut devices = devices_for(&rig.rig, dry_run.then_some(&dry), plan.seed, initial, Some(&run.abs(WIRE_LOG)))?;
    devices.composer = devices.composer.or(capture_composer);
    devices.camera_noise = capture_noise(&rig.rig, rig.folder.as_deref(), plan, dry_run);
    tracing::info!("{}", if dry_run { format!("dry run on {}", simulator.describe()) } else { "capture on the rig's devices".to_string() });
    let name = run.name.clone();
    let (setup, sim, clock) = setup(run.clone(), plan.clone(), rig.rig.clone(), devices, dry_run, opts);
    let started = clock.now();
    let outcome = Session::start_new(setup, &name)?;
    Ok(RunResult { run, outcome, sim, clock_secs: clock.now().secs_since(started), simulator: dry_run.then_some(simulator) })
}

fn setup(run: RunDir, plan: Plan, rig: RigFile, d: Devices, dry_run: bool, mut opts: RunOptions) -> (SessionSetup, Option<SimHandles>, Arc<dyn Clock>) {
    if let (Some(hook), Some(handles)) = (opts.on_sim_devices.take(), d.sim.as_ref()) {
        hook(handles);
    }
    let setup = SessionSetup {
        run,
        plan,
        rig,
        devices: d.set,
        clock: d.clock.clone(),
        virtual_clock: d.virtual_clock,
        storage: opts.storage,
        inbox: opts.inbox,
        pause: opts.pause,
        suspend: opts.suspend,
        observer: opts.observer,
        progress: opts.progress,
        software: software(),
        dry_run,
        threads: opts.threads,
        composer: d.composer,
        pose_sink: d.pose_sink,
        camera_noise: d.camera_noise,
    };
    (setup, d.sim, d.clock)
}

fn park_position(rig: &RigFile) -> PanTiltPosition {
    PanTiltPosition {
        pan_rad: rig.pan_tilt.park_pan_deg.unwrap_or(0.0).to_radians(),
        tilt_rad: rig.pan_tilt.park_tilt_deg.unwrap_or(0.0).to_radians(),
    }
}

/// The run's own copy of its rig file, checked against the hash its plan recorded.
pub fn run_rig(run: &RunDir, plan: &Plan) -> Result<RigFile, RunError> {
    let path = run.abs(RIG_COPY);
    let text = std::fs::read_to_string(&path).map_err(|e| RecordsError::io(&path, "read rig copy", e))?;
    let hash = ContentHash::of(text.as_bytes());
    if hash != plan.rig_sha256 {
        return Err(RunError::Rig(format!("{}: hashes to {hash}, but the run was planned on {}", path.display(), plan.rig_sha256)));
    }
    RigFile::parse(&text, &path.display().to_string()).map_err(|e| RunError::Rig(e.to_string()))
}

/// The run's rig copy's `[world]`, resolved for the twin: the object's `mesh_file`
/// relative to the folder the rig was first loaded from (`plan.json` records it).
fn run_world(run: &RunDir, rig: &RigFile, folder: Option<&Path>) -> Result<Option<World>, RunError> {
    let Some(spec) = &rig.world else { return Ok(None) };
    let path = run.abs(RIG_COPY);
    let text = std::fs::read_to_string(&path).map_err(|e| RecordsError::io(&path, "read rig copy", e))?;
    let world = World::resolve(spec, rig, folder, &text, &path.display().to_string()).map_err(|e| RunError::Rig(e.to_string()))?;
    Ok(Some(world))
}

/// The devices a recorded run runs on again: for a dry run the simulator `plan.json`
/// recorded (the twin's world from the run's rig copy), else the rig's drivers.
fn recorded_devices(run: &RunDir, rig: &RigFile, plan_file: &PlanFile, seed: u64, initial: PanTiltPosition, opts: Option<&RunOptions>) -> Result<Devices, RunError> {
    // The world renders a twin run, and composes a resumed run's probe frames.
    let composes = opts.is_some() && plan_file.plan.probe.is_some();
    let world = match (plan_file.dry_run, plan_file.dry_simulator) {
        (true, DrySimulator::Twin) => run_world(run, rig, plan_file.rig_folder.as_deref())?,
        (true, DrySimulator::Plain) if composes => run_world(run, rig, plan_file.rig_folder.as_deref())?,
        _ => None,
    };
    let defaults = crate::twin_world::TwinRenderOptions::dry_run();
    let threads = opts.map_or(1, |o| o.threads);
    let dry = DryRunSim {
        simulator: plan_file.dry_simulator,
        world: world.as_ref(),
        twin_render: opts.map_or(&defaults, |o| &o.twin_render),
        threads,
        // Making a rig safe shows no pattern; only a resumed run composes.
        probe: opts.and(plan_file.plan.probe.as_ref()),
        plan: &plan_file.plan,
        // ... and only a resumed run goes on building its SLF.
        slf_run: opts.is_some().then_some(run),
    };
    // A resumed capture composes from the calibration it was planned with.
    let capture_composer = if opts.is_some() { capture_composer(rig, plan_file.rig_folder.as_deref(), &plan_file.plan, plan_file.dry_run)? } else { None };
    let mut devices = devices_for(rig, plan_file.dry_run.then_some(&dry), seed, initial, Some(&run.abs(WIRE_LOG)))?;
    devices.composer = devices.composer.or(capture_composer);
    devices.camera_noise = capture_noise(rig, plan_file.rig_folder.as_deref(), &plan_file.plan, plan_file.dry_run);
    Ok(devices)
}

/// A capture's calibrated camera noise; `None` in a dry run (the simulation's is the
/// truth there) or where the calibration holds no photon transfer for the plan's first
/// camera (the rig's simulation parameters or the defaults stand in, as the log says).
fn capture_noise(rig: &RigFile, folder: Option<&Path>, plan: &Plan, dry_run: bool) -> Option<crate::engine::accumulate::CameraNoise> {
    if dry_run {
        return None;
    }
    let camera = plan.template.cameras.first()?;
    let noise = crate::probe_frames::plan_calibration(rig, folder, plan).ok().and_then(|set| crate::probe_frames::capture_camera_noise(&set, camera));
    if noise.is_none() {
        tracing::warn!("rig {}: no photon transfer calibrated for the plan's first camera: H's variances use the rig's simulation parameters", rig.name);
    }
    noise
}

/// A capture's probe compositor (`probe_frames::capture_probe_frames`); `None` for a
/// dry run (its simulator composes) or a plan without a probe.
fn capture_composer(rig: &RigFile, folder: Option<&Path>, plan: &Plan, dry_run: bool) -> Result<Option<Box<dyn crate::engine::PatternComposer>>, RunError> {
    let Some(probe) = plan.probe.as_ref().filter(|_| !dry_run) else { return Ok(None) };
    let frames = crate::probe_frames::capture_probe_frames(rig, folder, plan, probe).map_err(|e| RunError::Rig(format!("rig {}: {e}", rig.name)))?;
    match &frames.cpu_reason {
        None => tracing::info!("probe frames composed by shaders/compose.wgsl from {}", rig.calibration_file),
        Some(why) => tracing::warn!("probe frames composed by the CPU reference of shaders/compose.wgsl (no GPU: {why}) from {}", rig.calibration_file),
    }
    Ok(Some(Box::new(frames)))
}

/// Close a crashed run's records (torn last line, partial pose, orphaned files) and
/// leave it resumable. Also used by `resume` on a run that was not closed.
pub fn recover_run(run: &RunDir, storage: &dyn Storage) -> Result<RecoverReport, RunError> {
    let _lock = lock_run(run)?;
    if !run.journal_path().exists() {
        // Cut short between its plan and its first document: an empty journal makes
        // it an ordinary run that has not started.
        crate::records::Journal::create(&run.journal_path())?;
    }
    let report = recover(run, storage)?;
    let replayed = replay(run)?;
    let (state, exit, reason) = match replayed.progress.last_exit.filter(|_| report.already_closed) {
        // The process died after closing its records: the manifest may lag behind.
        Some(exit) => (manifest_state(exit), Some(exit), "closed by its last session".to_string()),
        None => (RunState::Interrupted, None, "recovered after the process ended without closing the run".to_string()),
    };
    let mut m = read_manifest(run).unwrap_or_else(|_| crate::records::Manifest {
        format_version: crate::records::MANIFEST_FORMAT_VERSION,
        run_id: run.id.clone(),
        run_name: run.name.clone(),
        state,
        pid: None,
        sequence_source: replayed.plan.sequence_source.clone(),
        rig_name: replayed.plan.rig_name.clone(),
        poses_planned: replayed.plan.totals.poses,
        poses_done: 0,
        events_committed: 0,
        exit_status: None,
        reason: None,
        updated_utc: String::new(),
    });
    m.state = state;
    m.exit_status = exit;
    m.pid = None;
    m.poses_done = replayed.progress.committed_poses.len();
    m.events_committed = replayed.progress.next_seq.saturating_sub(1);
    m.reason = Some(reason);
    m.updated_utc = crate::records::utc_now_string();
    write_manifest(storage, run, &m)?;
    Ok(report)
}

fn manifest_state(exit: ExitStatus) -> RunState {
    match exit {
        ExitStatus::Done => RunState::Done,
        ExitStatus::Stopped => RunState::Stopped,
        ExitStatus::Halted => RunState::Halted,
        ExitStatus::Paused => RunState::Paused,
        ExitStatus::Failed => RunState::Failed,
        ExitStatus::Broken => RunState::Broken,
    }
}

/// Make the rig safe after a crash: bring the devices up and take the cleanup path
/// without any motion (blank, halt, torque as configured, cameras stopped).
pub fn make_rig_safe(run: &RunDir) -> Result<(), RunError> {
    let replayed = replay(run)?;
    let rig = run_rig(run, &replayed.plan)?;
    let plan_file = read_plan_file(run)?;
    let d = recorded_devices(run, &rig, &plan_file, replayed.plan.seed, initial_pan_tilt(&replayed.progress), None)?;
    let active = crate::engine::devices::bring_up(d.set, &d.clock).map_err(|e| RunError::Rig(e.to_string()))?;
    crate::engine::devices::cleanup(
        active,
        &crate::engine::devices::CleanupOptions { park: None, torque_after: rig.pan_tilt.torque_after_run },
        &d.clock,
    )
    .map_err(|e| RunError::Rig(e.to_string()))?;
    Ok(())
}

/// Continue a run from its last committed pose, recovering it first if its last
/// session did not close it.
pub fn resume_run(run: &RunDir, opts: RunOptions) -> Result<RunResult, RunError> {
    let replayed = replay(run)?;
    if replayed.uncommitted_tail || replayed.progress.last_exit.is_none() {
        // Run recovery under the lock (it refuses a live run), then release it for
        // the session, which takes it again.
        let report = recover_run(run, &*opts.storage)?;
        tracing::info!(
            "recovered {}: {} torn bytes, {} uncommitted documents, {} orphaned files removed",
            run.path.display(),
            report.torn_bytes,
            report.uncommitted_docs,
            report.orphans_removed.len()
        );
    }
    let _lock = lock_run(run)?;
    let replayed = replay(run)?;
    if replayed.progress.last_exit == Some(ExitStatus::Done) {
        return Err(RunError::Complete { run: run.path.display().to_string() });
    }
    let rig = run_rig(run, &replayed.plan)?;
    let plan_file = read_plan_file(run)?;
    let dry_run = plan_file.dry_run;
    let simulator = dry_run.then_some(plan_file.dry_simulator);
    let devices = recorded_devices(run, &rig, &plan_file, replayed.plan.seed, initial_pan_tilt(&replayed.progress), Some(&opts))?;
    if let Some(s) = simulator {
        tracing::info!("resumed dry run on {} (as recorded in {PLAN_FILE})", s.describe());
    }
    let (setup, sim, clock) = setup(run.clone(), replayed.plan.clone(), rig, devices, dry_run, opts);
    let started = clock.now();
    let outcome = if replayed.started {
        Session::resume(setup, replayed.progress, "resumed")?
    } else {
        Session::start_over(setup, &run.name)?
    };
    Ok(RunResult { run: run.clone(), outcome, sim, clock_secs: clock.now().secs_since(started), simulator })
}
