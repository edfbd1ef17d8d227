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
