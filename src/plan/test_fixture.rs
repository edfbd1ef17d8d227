//! A temp folder with the sim rig at `<tmp>/sim/` and a sequence beside it, so the
//! paths in error messages are stable once the temp path is filtered to `[TMP]`.

use super::{compile, resolve_rig, CompileOptions, Plan, SequenceSource};
use std::path::{Path, PathBuf};
use vilcap_scene::InputError;

/// A small sequence on the sim rig that compiles; tests break one thing in it.
pub const BASE: &str = r#"format_version = 1
name = "base"
rig = "sim"
seed = 7
settle_secs = 0.25
speed_deg_per_sec = 45.0
accel_deg_per_sec2 = 90.0

[[patterns]]
name = "white"
drive = [1.0, 1.0, 1.0]
exposure_secs = 0.02
weight = 1.0

[[patterns]]
name = "black"
drive = [0.0, 0.0, 0.0]
exposure_secs = 0.02
weight = -1.0

[[segments]]
kind = "views"
views_deg = [[10.0, 0.0], [-20.0, 5.0]]

[[segments]]
kind = "grid"
pan_start_deg = -90.0
pan_stop_deg = 90.0
pan_step_deg = 45.0
tilt_deg = [0.0, 20.0]

[[segments]]
kind = "adaptive"
count = 2
chooser = "farthest-first"
views_deg = [[-120.0, 10.0], [120.0, 10.0], [0.0, -30.0]]
"#;

pub struct Fixture {
    pub dir: tempfile::TempDir,
}

impl Fixture {
    pub fn new() -> Fixture {
        let dir = tempfile::tempdir().expect("temp dir");
        let rig_dir = dir.path().join("sim");
        std::fs::create_dir_all(&rig_dir).expect("rig dir");
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration/sim");
        for f in ["rig.toml", "calibration.toml"] {
            std::fs::copy(root.join(f), rig_dir.join(f)).expect("copy sim rig");
        }
        Fixture { dir }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    pub fn opts(&self, dry_run: bool) -> CompileOptions {
        CompileOptions { dry_run, calibration_root: self.path().to_path_buf() }
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path().join(name);
        std::fs::write(&p, text).expect("write fixture file");
        p
    }

    /// Write `text` as `seq.toml`, resolve its rig and compile it.
    pub fn compile(&self, text: &str, dry_run: bool) -> Result<Plan, InputError> {
        let seq = SequenceSource::load(&self.write("seq.toml", text))?;
        let opts = self.opts(dry_run);
        let rig = resolve_rig(&seq, &opts)?;
        compile(&seq, &rig, &opts)
    }

    /// The error compiling `text` gives; a test failure if it compiles.
    pub fn error(&self, text: &str) -> InputError {
        match self.compile(text, true) {
            Ok(_) => panic!("expected an input error, the sequence compiled:\n{text}"),
            Err(e) => e,
        }
    }

    /// Snapshot settings: the temp path becomes `[TMP]`, content hashes `sha256:[HASH]`
    /// (the sim rig's hash changes whenever its file does, and is not what is tested).
    pub fn settings(&self) -> insta::Settings {
        let mut s = insta::Settings::clone_current();
        s.add_filter(&regex_escape(&self.path().display().to_string()), "[TMP]");
        s.add_filter(r"sha256:[0-9a-f]{64}", "sha256:[HASH]");
        s
    }
}

/// `BASE` with `from` replaced by `to` once; `from` must be there, or the test would
/// silently test the unbroken sequence.
pub fn base_with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "fixture text lacks {from:?}");
    BASE.replacen(from, to, 1)
}

fn regex_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len() * 2);
    for c in s.chars() {
        if "\\.+*?()|[]{}^$#&-~".contains(c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}
