//! A capture controlled as lab staff would: Ctrl-C (SIGINT) pauses at the next
//! checkpoint and a second within 10 s aborts; `vilcap stop RUN` from another terminal
//! stops it; `vilcap resume RUN` finishes it; control of a run nobody runs is refused.

use crate::support::{only_run, vilcap_cmd, wait_until};
use std::path::Path;
use std::process::Child;
use std::time::Duration;

/// Three poses on the plain simulated rig, in real time: a few seconds.
const SLOW: &str = r#"format_version = 1
name = "control"
rig = "sim"
seed = 8
settle_secs = 0.3
speed_deg_per_sec = 60.0
accel_deg_per_sec2 = 120.0

[[patterns]]
name = "white"
drive = [1.0, 1.0, 1.0]
exposure_secs = 0.05
weight = 1.0

[[segments]]
kind = "views"
views_deg = [[-10.0, 0.0], [10.0, 0.0], [30.0, 0.0]]
"#;

const BOUND: Duration = Duration::from_secs(60);

fn start_capture(dir: &Path) -> (Child, std::path::PathBuf) {
    let seq = dir.join("control.toml");
    std::fs::write(&seq, SLOW).unwrap();
    let runs = dir.join("runs");
    let child = vilcap_cmd(&runs, &["capture", seq.to_str().unwrap()]).spawn().unwrap();
    // The capture is live once its journal has its start document.
    wait_until("the run to start", BOUND, || {
        vilcap::records::RunDir::list(&runs).unwrap_or_default().first().is_some_and(|r| {
            std::fs::read_to_string(r.journal_path()).unwrap_or_default().contains("\"doc\":\"start\"")
        })
    });
    (child, only_run(&runs))
}

fn sigint(child: &Child) {
    // SAFETY: kill(2) with a child's pid and SIGINT has no memory effects.
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(rc, 0);
}

fn exit_code(child: Child) -> i32 {
    let out = child.wait_with_output().unwrap();
    out.status.code().unwrap_or_else(|| panic!("killed by a signal: {}", String::from_utf8_lossy(&out.stderr)))
}

fn last_stop_status(run: &Path) -> String {
    let journal = std::fs::read_to_string(run.join("journal.jsonl")).unwrap();
    let stop = journal.lines().rev().find(|l| l.contains("\"doc\":\"stop\"")).expect("a stop document");
    let v: serde_json::Value = serde_json::from_str(stop).unwrap();
    v["exit_status"].as_str().unwrap().to_string()
}

#[test]
fn ctrl_c_pauses_at_the_next_checkpoint_and_resume_finishes_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (child, run) = start_capture(tmp.path());
    sigint(&child);
    assert_eq!(exit_code(child), 5, "paused");
    assert_eq!(last_stop_status(&run), "paused");
    let out = vilcap_cmd(&tmp.path().join("runs"), &["resume", run.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(last_stop_status(&run), "done");
}

#[test]
fn a_second_ctrl_c_aborts() {
    let tmp = tempfile::tempdir().unwrap();
    let (mut child, run) = start_capture(tmp.path());
    // Two signals sent at once may arrive as one: send the second only once the first
    // has been taken (the handler says so on stderr).
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::BufRead;
        for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    sigint(&child);
    loop {
        let line = rx.recv_timeout(BOUND).expect("the Ctrl-C handler answers");
        if line.contains("pausing at the next checkpoint") {
            break;
        }
    }
    sigint(&child);
    assert_eq!(exit_code(child), 1, "aborted runs exit as failed");
    assert_eq!(last_stop_status(&run), "failed");
}

#[test]
fn stop_from_another_terminal_stops_the_capture_and_control_of_a_dead_run_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let (child, run) = start_capture(tmp.path());
    let runs = tmp.path().join("runs");
    let out = vilcap_cmd(&runs, &["stop", run.to_str().unwrap(), "--reason", "lunch"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(exit_code(child), 3, "stopped");
    assert_eq!(last_stop_status(&run), "stopped");
    let journal = std::fs::read_to_string(run.join("journal.jsonl")).unwrap();
    assert!(journal.contains("\"reason\":\"lunch\""), "the reason is journaled");
    let out = vilcap_cmd(&runs, &["pause", run.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(8), "nobody runs it now");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("no process is running this run"), "{stderr}");
}

#[test]
fn control_of_a_folder_that_is_not_a_run_is_a_bad_argument() {
    let tmp = tempfile::tempdir().unwrap();
    let out = vilcap_cmd(&tmp.path().join("runs"), &["stop", tmp.path().to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("is not a run folder"), "{stderr}");
}
