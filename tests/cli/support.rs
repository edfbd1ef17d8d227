//! Running the binary against the repository's rigs, with runs in a temp dir.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

pub fn calibration_root() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/calibration")
}

/// `vilcap --quiet --runs-root R --calibration-root <repo>/calibration ARGS`, with no
/// terminal on stdin (so a paused run exits) and its output captured.
pub fn vilcap_cmd(runs_root: &Path, args: &[&str]) -> Command {
    vilcap_cmd_in(runs_root, Path::new(calibration_root()), args)
}

/// The same against another calibration root (a rig written by the test).
pub fn vilcap_cmd_in(runs_root: &Path, calibration_root: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vilcap"));
    cmd.arg("--quiet")
        .arg("--runs-root")
        .arg(runs_root)
        .arg("--calibration-root")
        .arg(calibration_root)
        .args(args)
        .env_remove("VILCAP_CRASH_AT")
        .env_remove("VILCAP_FREE_BYTES")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    cmd
}

pub fn only_run(runs_root: &Path) -> PathBuf {
    let runs: Vec<PathBuf> = vilcap::records::RunDir::list(runs_root).unwrap().into_iter().map(|r| r.path).collect();
    assert_eq!(runs.len(), 1, "{runs:?}");
    runs[0].clone()
}

/// Wait (real time, bounded with a wide margin) until `ready` holds.
pub fn wait_until(what: &str, bound: Duration, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < bound, "timed out after {bound:?} waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}
