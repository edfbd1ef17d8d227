//! The real binary, killed by the test-only crash hook (`VILCAP_CRASH_AT=<point>:<k>`,
//! feature `test-hooks`) at ten seeded (point, k), recovers and resumes to the same
//! records as an uninterrupted run.


use std::path::Path;
use crate::support::only_run;
use vilcap::records::{comparable_records, is_temp_file, RunDir};

const FIXED_TWO_POSES: &str = r#"
format_version = 1
name = "crash"
rig = "sim"
seed = 99
keep_raw_frames = true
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
views_deg = [[-30.0, 0.0], [30.0, 10.0]]
"#;

/// Points the hook knows, with how often each is passed in this plan's uninterrupted run
/// (2 poses × 2 frames, kept raw: 4 frame files + 2 pose results + manifests).
const POINTS: [(&str, u64); 6] = [
    ("engine.mid-pose", 4),
    ("storage.after-write", 12),
    ("storage.after-rename", 12),
    ("journal.mid-append", 5),
    ("engine.before-commit", 2),
    ("engine.after-commit", 2),
];

fn vilcap(runs_root: &Path, args: &[&str], crash_at: Option<&str>) -> std::process::ExitStatus {
    let mut cmd = crate::support::vilcap_cmd(runs_root, args);
    if let Some(at) = crash_at {
        cmd.env("VILCAP_CRASH_AT", at);
    }
    cmd.status().expect("run vilcap")
}

fn files_under(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for sub in ["frames", "poses"] {
        let mut stack = vec![dir.join(sub)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.push(p.strip_prefix(dir).unwrap().display().to_string());
                }
            }
        }
    }
    out.sort();
    out
}

/// Ten (point, k) pairs from a fixed seed, with mid-pose and mid-rename forced in.
fn seeded_points() -> Vec<(String, u64)> {
    let mut state: u64 = 0x5eed_cafe;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        state >> 33
    };
    let mut out = vec![("engine.mid-pose".to_string(), 3), ("storage.after-rename".to_string(), 5)];
    while out.len() < 10 {
        let (point, n) = POINTS[(next() % POINTS.len() as u64) as usize];
        let k = 1 + next() % n;
        if !out.iter().any(|(p, q)| p == point && *q == k) {
            out.push((point.to_string(), k));
        }
    }
    out
}

#[test]
fn the_binary_killed_at_ten_seeded_points_recovers_and_resumes_to_the_same_records() {
    let tmp = tempfile::tempdir().unwrap();
    let seq = tmp.path().join("crash.toml");
    std::fs::write(&seq, FIXED_TWO_POSES).unwrap();
    let seq = seq.to_str().unwrap();

    let reference_root = tmp.path().join("reference");
    assert!(vilcap(&reference_root, &["dry-run", "--plain-sim", seq], None).success());
    let reference = RunDir::open(&only_run(&reference_root)).unwrap();
    let expected = comparable_records(&reference).unwrap();
    let expected_files = files_under(&reference.path);
    assert_eq!(expected_files.len(), 6, "4 raw frames and 2 pose results: {expected_files:?}");

    for (point, k) in seeded_points() {
        let root = tmp.path().join(format!("{point}-{k}"));
        let at = format!("{point}:{k}");
        let crashed = vilcap(&root, &["dry-run", "--plain-sim", seq], Some(&at));
        assert!(!crashed.success(), "{at}: the hook must kill the run");
        let run = only_run(&root);
        let run_arg = run.to_str().unwrap();
        assert!(vilcap(&root, &["recover", run_arg], None).success(), "{at}: recover");
        let resumed = vilcap(&root, &["resume", run_arg], None);
        assert_eq!(resumed.code(), Some(0), "{at}: resume must finish the run");
        let got = comparable_records(&RunDir::open(&run).unwrap()).unwrap();
        assert_eq!(got, expected, "{at}: records differ from the uninterrupted run's");
        assert_eq!(files_under(&run), expected_files, "{at}: frame and pose files");
        for f in files_under(&run) {
            assert!(!is_temp_file(Path::new(&f).file_name().unwrap().to_str().unwrap()), "{at}: temp file {f} left");
            let a = std::fs::read(run.join(&f)).unwrap();
            let b = std::fs::read(reference.path.join(&f)).unwrap();
            assert!(a == b, "{at}: {f} differs from the uninterrupted run's");
        }
    }
}
