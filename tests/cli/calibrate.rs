//! `vilcap calibrate`: the wizard on a copy of the twin rig, driven through a
//! pseudo-terminal with one redo, and unattended from a steps file; each leaves a
//! complete calibration that the rig file names and a dry run accepts.

use crate::support::vilcap_cmd_in;
use std::io::{Read, Write};
use std::os::fd::FromRawFd;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use vilcap_scene::calibration::CalibrationSet;
use vilcap_scene::LoadedRig;

/// Every step, made cheap where a step has a size to choose.
const STEPS: &str = r#"
format_version = 1
seed = 11
max_attempts = 2
[params.intrinsics]
views = 12
"#;

/// One pose of the calibrated twin rig.
const ONE_POSE: &str = r#"
format_version = 1
name = "after-calibration"
rig = "twin"
seed = 5
settle_secs = 0.1
speed_deg_per_sec = 40.0
accel_deg_per_sec2 = 80.0

[[patterns]]
name = "white"
drive = [1.0, 1.0, 1.0]
exposure_secs = 0.01
weight = 1.0

[[segments]]
kind = "views"
views_deg = [[0.0, 0.0]]
"#;

/// A calibration root with a copy of the twin rig (rig file and its placeholder
/// calibration).
fn twin_root(tmp: &Path) -> PathBuf {
    let root = tmp.join("calibration");
    let dir = root.join("twin");
    std::fs::create_dir_all(&dir).unwrap();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration/twin");
    for f in ["rig.toml", "calibration.toml"] {
        std::fs::copy(repo.join(f), dir.join(f)).unwrap();
    }
    root
}

/// The rig loads with what the wizard saved, the calibration has every table a full
/// run of the steps fills, and a dry run on the rig accepts it.
fn assert_complete_and_accepted(tmp: &Path, root: &Path) -> CalibrationSet {
    let rig_file = root.join("twin/rig.toml");
    let rig = LoadedRig::load(&rig_file).unwrap_or_else(|e| panic!("{e}"));
    let set = rig.load_calibration().unwrap_or_else(|e| panic!("{e}")).expect("a rig file's calibration");
    let p = set.provenance.as_ref().expect("provenance");
    assert_eq!(p.source, vilcap_scene::calibration::CalibrationSource::Measured);
    assert!(set.projector_response.is_some() && set.pan_tilt.is_some() && set.mesh_registration.is_some() && set.screen_flat_field.is_some(), "{set:?}");
    let screen = set.screen.as_ref().expect("screen");
    assert!(!screen.planes.is_empty() && screen.dense_map.is_some(), "planar homographies and the sphere's dense map");
    let cam = set.camera("cam0").expect("cam0");
    for (table, there) in [
        ("intrinsics", cam.intrinsics.is_some()),
        ("response", cam.response.is_some()),
        ("photon_transfer", cam.photon_transfer.is_some()),
        ("dark", cam.dark.is_some()),
        ("flat_field", cam.flat_field.is_some()),
        ("mixing", cam.mixing.is_some()),
        ("black_level", cam.black_level.is_some()),
        ("colour", cam.colour.is_some()),
    ] {
        assert!(there, "cam0 has no {table}");
    }
    for step in ["intrinsics", "photon_transfer", "camera_response", "dark", "camera_flat_field", "planar_screen", "sphere", "screen_flat_field", "projector_colour", "colour_transform", "kinematics", "registration"] {
        assert!(p.residuals.keys().any(|k| k.starts_with(&format!("{step}."))), "no residuals from {step}: {:?}", p.residuals);
    }
    // The previous (placeholder) calibration is kept under its hash.
    let kept: Vec<_> = std::fs::read_dir(root.join("twin")).unwrap().flatten().map(|e| e.file_name().to_string_lossy().to_string()).filter(|n| n.starts_with("calibration-")).collect();
    assert_eq!(kept.len(), 1, "{kept:?}");

    let seq = tmp.join("one.toml");
    std::fs::write(&seq, ONE_POSE).unwrap();
    let out = vilcap_cmd_in(&tmp.join("runs"), root, &["dry-run", seq.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    set
}

#[test]
fn the_wizard_runs_unattended_from_a_steps_file_and_a_dry_run_accepts_its_calibration() {
    let tmp = tempfile::tempdir().unwrap();
    let root = twin_root(tmp.path());
    let steps = tmp.path().join("steps.toml");
    std::fs::write(&steps, STEPS).unwrap();
    let before = std::fs::read_to_string(root.join("twin/rig.toml")).unwrap();
    let out = vilcap_cmd_in(&tmp.path().join("runs"), &root, &["calibrate", "twin", "--non-interactive", "--steps", steps.to_str().unwrap()]).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{said}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(said.contains("[12/12] registration") && said.contains("saved "), "{said}");
    // Only the hash line of the rig file changed.
    let after = std::fs::read_to_string(root.join("twin/rig.toml")).unwrap();
    let differ: Vec<(&str, &str)> = before.lines().zip(after.lines()).filter(|(a, b)| a != b).collect();
    assert_eq!(differ.len(), 1, "{differ:?}");
    assert!(differ[0].1.starts_with("calibration_sha256 = \"sha256:"), "{differ:?}");
    // Targets to print and the previews were written beside the rig.
    assert!(root.join("twin/wizard/targets/board-6x5.svg").is_file());
    assert!(std::fs::read_dir(root.join("twin/wizard/preview")).unwrap().count() > 0);
    assert_complete_and_accepted(tmp.path(), &root);

    // A second, partial run redoes one step and keeps the rest.
    std::fs::write(&steps, "format_version = 1\nseed = 12\nsteps = [\"dark\"]\n").unwrap();
    let out = vilcap_cmd_in(&tmp.path().join("runs"), &root, &["calibrate", "twin", "--non-interactive", "--steps", steps.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
    let set = LoadedRig::load(&root.join("twin/rig.toml")).unwrap().load_calibration().unwrap().unwrap();
    let cam = set.camera("cam0").unwrap();
    assert!(cam.intrinsics.is_some() && cam.dark.is_some() && set.pan_tilt.is_some(), "the tables not redone are kept");
}

#[test]
fn the_wizard_refuses_no_terminal_without_non_interactive_and_a_bad_steps_file() {
    let tmp = tempfile::tempdir().unwrap();
    let root = twin_root(tmp.path());
    let out = vilcap_cmd_in(&tmp.path().join("runs"), &root, &["calibrate", "twin"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--non-interactive"));
    let steps = tmp.path().join("bad.toml");
    std::fs::write(&steps, "format_version = 1\nsteps = [\"intrinsic\"]\n").unwrap();
    let out = vilcap_cmd_in(&tmp.path().join("runs"), &root, &["calibrate", "twin", "--non-interactive", "--steps", steps.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.toml:2:") && err.contains("no step `intrinsic`"), "{err}");
}

/// A pseudo-terminal in its default (cooked, echoing) mode, as a person's terminal is.
struct Terminal {
    master: std::fs::File,
    said: Arc<Mutex<String>>,
    seen: usize,
}

impl Terminal {
    fn spawn(mut cmd: Command) -> (Terminal, Child) {
        // SAFETY: plain libc calls on descriptors this test owns.
        let (master, slave) = unsafe {
            let m = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY);
            assert!(m >= 0, "posix_openpt");
            assert_eq!(libc::grantpt(m), 0);
            assert_eq!(libc::unlockpt(m), 0);
            let mut buf = [0 as libc::c_char; 128];
            assert_eq!(libc::ptsname_r(m, buf.as_mut_ptr(), buf.len()), 0);
            let name = std::ffi::CStr::from_ptr(buf.as_ptr()).to_string_lossy().into_owned();
            (std::fs::File::from_raw_fd(m), std::fs::OpenOptions::new().read(true).write(true).open(name).unwrap())
        };
        let child = cmd
            .stdin(Stdio::from(slave.try_clone().unwrap()))
            .stdout(Stdio::from(slave.try_clone().unwrap()))
            .stderr(Stdio::from(slave))
            .spawn()
            .unwrap();
        let said = Arc::new(Mutex::new(String::new()));
        let (mut reader, sink) = (master.try_clone().unwrap(), said.clone());
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            // EIO once the child has exited and the slave is closed.
            while let Ok(n) = reader.read(&mut buf) {
                if n == 0 {
                    break;
                }
                sink.lock().unwrap().push_str(&String::from_utf8_lossy(&buf[..n]));
            }
        });
        (Terminal { master, said, seen: 0 }, child)
    }

    /// Wait for `text` after what was already seen; then answer `reply` (a line).
    fn expect_then(&mut self, text: &str, reply: &str) {
        self.expect(text);
        self.master.write_all(format!("{reply}\n").as_bytes()).unwrap();
    }

    /// Wait for `text` after what was already seen.
    fn expect(&mut self, text: &str) {
        let start = Instant::now();
        loop {
            {
                let said = self.said.lock().unwrap();
                if let Some(i) = said[self.seen..].find(text) {
                    self.seen += i + text.len();
                    break;
                }
                // A failed check or an error would leave the wizard waiting for another answer.
                for stop in ["Some checks FAIL", "vilcap: error"] {
                    assert!(!said[self.seen..].contains(stop), "waiting for `{text}`, the terminal shows:\n{}", &said[self.seen..]);
                }
                assert!(start.elapsed() < Duration::from_secs(900), "waited 15 min for `{text}`; the terminal shows:\n{}", &said[self.seen..]);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn all(&self) -> String {
        self.said.lock().unwrap().clone()
    }
}

#[test]
fn the_wizard_driven_through_a_terminal_with_one_redo_saves_a_calibration_a_dry_run_accepts() {
    let tmp = tempfile::tempdir().unwrap();
    let root = twin_root(tmp.path());
    let steps = tmp.path().join("steps.toml");
    std::fs::write(&steps, STEPS).unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vilcap"));
    cmd.arg("--calibration-root").arg(&root).args(["calibrate", "twin", "--steps"]).arg(&steps).env_remove("VILCAP_CRASH_AT");
    let (mut term, mut child) = Terminal::spawn(cmd);
    // A live look at the board first, then the step.
    term.expect_then("[1/12] intrinsics", "p");
    term.expect_then("camera preview (the board now (view 0)", "");
    // The first step is redone once, then accepted; the rest accepted as they come.
    term.expect_then("to accept, r to redo", "r");
    term.expect("measuring (attempt 2)");
    term.expect_then("to accept, r to redo", "a");
    for (i, step) in ["photon-transfer", "camera-response", "dark", "camera-flat-field", "planar-screen", "sphere", "screen-flat-field", "projector-colour", "colour-transform", "kinematics", "registration"].iter().enumerate() {
        if *step == "sphere" {
            term.expect_then(&format!("[{}/12] {step}", i + 2), "p");
            term.expect_then("camera preview (the mirrored sphere now", "");
        } else {
            term.expect_then(&format!("[{}/12] {step}", i + 2), "");
        }
        term.expect_then("to accept, r to redo", "");
    }
    term.expect_then("[Y/n]", "y");
    let status = child.wait().unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let said = term.all();
    assert_eq!(status.code(), Some(0), "{said}");
    assert!(said.contains("camera preview ("), "a preview was drawn:\n{said}");
    let set = assert_complete_and_accepted(tmp.path(), &root);
    let inputs = &set.provenance.as_ref().unwrap().inputs;
    assert!(inputs.iter().any(|i| i == "intrinsics: accepted on attempt 2"), "{inputs:?}");
}
