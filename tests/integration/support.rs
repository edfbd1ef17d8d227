//! Shared test helpers: plans compiled from sequences, runs in fresh temp dirs.

use std::path::{Path, PathBuf};
use vilcap::plan::{compile, resolve_rig, CompileOptions, Plan, SequenceSource};
use vilcap_scene::LoadedRig;

pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn options() -> CompileOptions {
    CompileOptions { dry_run: true, calibration_root: repo_root().join("calibration") }
}

/// A sequence from its text, as if it sat in `dir/name.toml`, against the repo's rigs.
pub fn plan_from_text(dir: &Path, name: &str, text: &str) -> (Plan, LoadedRig) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let seq = SequenceSource::load(&path).unwrap();
    let opts = options();
    let rig = resolve_rig(&seq, &opts).unwrap();
    let plan = compile(&seq, &rig, &opts).unwrap_or_else(|e| panic!("{e}"));
    (plan, rig)
}

pub fn demo_plan() -> (Plan, LoadedRig) {
    let seq = SequenceSource::embedded_demo();
    let opts = options();
    let rig = resolve_rig(&seq, &opts).unwrap();
    (compile(&seq, &rig, &opts).unwrap(), rig)
}

/// A two-pose sequence on the sim rig, small and quick: the resume and crash tests' plan.
pub const TWO_POSES: &str = r#"
format_version = 1
name = "two-poses"
rig = "sim"
seed = 5
settle_secs = 0.1
speed_deg_per_sec = 40.0
accel_deg_per_sec2 = 80.0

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
views_deg = [[-20.0, 0.0], [20.0, 10.0]]

[[segments]]
kind = "adaptive"
count = 1
chooser = "farthest-first"
views_deg = [[60.0, 0.0], [-60.0, 5.0]]
"#;

// ---- Added for the engine, interruption, exit-state and suspend tests. ----

/// The TWO_POSES plan, its sequence file written into `dir`.
pub fn two_poses_plan(dir: &Path) -> (Plan, LoadedRig) {
    plan_from_text(dir, "two-poses", TWO_POSES)
}

/// The one run folder under `runs_root` (for a session that returned an error and so
/// no `RunResult`).
pub fn single_run_dir(runs_root: &Path) -> vilcap::records::RunDir {
    let mut runs = vilcap::records::RunDir::list(runs_root).unwrap();
    assert_eq!(runs.len(), 1, "expected exactly one run folder under {}", runs_root.display());
    runs.remove(0)
}

/// Every file under `dir` (recursively), `/`-separated relative path → sha256 of its bytes.
pub fn tree_hashes(dir: &Path) -> std::collections::BTreeMap<String, String> {
    use sha2::Digest;
    fn walk(base: &Path, dir: &Path, out: &mut std::collections::BTreeMap<String, String>) {
        if !dir.is_dir() {
            return;
        }
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(base, &path, out);
            } else {
                let rel = path.strip_prefix(base).unwrap().to_string_lossy().replace('\\', "/");
                let bytes = std::fs::read(&path).unwrap();
                out.insert(rel, hex::encode(sha2::Sha256::digest(&bytes)));
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// An observer that counts every observation (1-based) and, at observation `k`, returns
/// `act()`; every other observation continues. `seen` receives the running count.
pub fn act_at(
    k: usize,
    seen: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    mut act: impl FnMut() -> vilcap::engine::ObserverAction + Send + 'static,
) -> vilcap::engine::Observer {
    Box::new(move |_o| {
        let n = seen.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        if n == k {
            act()
        } else {
            vilcap::engine::ObserverAction::Continue
        }
    })
}

/// Every EXR file under `dir`, decoded: relative path → channels and attributes.
/// Non-EXR files appear with an empty image so that a stray file is still noticed.
pub fn exr_contents(dir: &Path) -> std::collections::BTreeMap<String, vilcap::records::ExrImage> {
    tree_hashes(dir)
        .into_keys()
        .map(|rel| {
            let image = if rel.ends_with(".exr") {
                vilcap::records::read_exr_channels(&dir.join(&rel)).unwrap()
            } else {
                vilcap::records::ExrImage { width: 0, height: 0, channels: Vec::new(), attributes: Default::default() }
            };
            (rel, image)
        })
        .collect()
}

/// A dry run whose test holds the simulated devices' handles before it starts
/// (through `RunOptions::on_sim_devices`).
pub fn start_session_on_sim(
    plan: &Plan,
    rig: &LoadedRig,
    runs_root: &Path,
    before: impl FnOnce(&vilcap_sim::SimHandles) + Send + 'static,
    observer: Option<vilcap::engine::Observer>,
    suspend: vilcap::engine::SuspendPolicy,
) -> (vilcap::records::RunDir, vilcap_sim::SimHandles, Result<vilcap::engine::SessionOutcome, vilcap::engine::EngineError>) {
    let opts = vilcap::runner::RunOptions {
        observer,
        suspend,
        pause: vilcap::engine::PauseBehavior::Exit,
        threads: 2,
        on_sim_devices: Some(Box::new(before)),
        ..plain()
    };
    let r = vilcap::runner::start_run(plan, rig, runs_root, true, opts).unwrap_or_else(|e| panic!("dry run: {e}"));
    (r.run, r.sim.expect("a dry run has simulated devices"), Ok(r.outcome))
}

/// Call `f` again while it fails only because the run's lock is held, for at most 2 s.
///
/// Why: the run lock is a `flock` on `RunDir::lock_path()`. When another test in this
/// binary spawns a process (`crash_binary`, with `--features test-hooks`), the forked
/// child shares every open file description of this process until it execs, including
/// a lock file that a session has just closed; re-taking the lock in that window (as
/// `recover_run` and `resume_run` do right after a session) sees `Busy`. A lock really
/// leaked by the library would outlast the 2 s and still fail the test.
pub fn retry_busy<T>(mut f: impl FnMut() -> Result<T, vilcap::runner::RunError>) -> Result<T, vilcap::runner::RunError> {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(2);
    loop {
        match f() {
            Err(vilcap::runner::RunError::Busy { .. }) if std::time::Instant::now() < deadline => std::thread::yield_now(),
            other => return other,
        }
    }
}

/// Run options for the engine's tests: the plain simulators, chosen explicitly. These
/// tests check the engine's logic (states, records, interruptions), not the pictures,
/// and the plain simulators keep them fast; the twin has its own tests (twin.rs).
pub fn plain() -> vilcap::runner::RunOptions {
    vilcap::runner::RunOptions { dry_simulator: Some(vilcap::runner::DrySimulator::Plain), ..Default::default() }
}
