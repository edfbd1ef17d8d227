//! Sequence → checked plan, shared by `plan`, `dry-run` and `capture`: everything is
//! validated (disk space included) before the first motion.

use crate::cli::args::Global;
use anyhow::Result;
use std::path::Path;
use vilcap::plan::{check_disk, compile, free_bytes, resolve_rig, CompileOptions, Plan, SequenceSource};
use vilcap_scene::{InputError, InputErrorKind, LoadedRig};

pub fn load_plan(sequence: Option<&Path>, global: &Global, dry_run: bool) -> Result<(Plan, LoadedRig)> {
    let seq = match sequence {
        Some(path) => SequenceSource::load(path)?,
        None => SequenceSource::embedded_demo(),
    };
    let opts = CompileOptions { dry_run, calibration_root: global.calibration_root.clone() };
    let rig = resolve_rig(&seq, &opts)?;
    let plan = compile(&seq, &rig, &opts)?;
    let free = free_space(&global.runs_root).map_err(|e| {
        InputError::new(InputErrorKind::Io, global.runs_root.display().to_string(), format!("cannot read free space: {e}"))
    })?;
    check_disk(&plan, &global.runs_root, free)?;
    Ok((plan, rig))
}

/// Free bytes where runs go. Tests may inject it (`VILCAP_FREE_BYTES`, test builds only).
fn free_space(runs_root: &Path) -> std::io::Result<u64> {
    #[cfg(feature = "test-hooks")]
    if let Ok(v) = std::env::var("VILCAP_FREE_BYTES") {
        return v.parse().map_err(|e| std::io::Error::other(format!("VILCAP_FREE_BYTES={v}: {e}")));
    }
    free_bytes(runs_root)
}
