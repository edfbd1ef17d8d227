//! Every category of malformed sequence (docs/input-errors.md), through the binary:
//! its exact one-line message naming the file (and line, column and field where the
//! fault has a place) and its exit code.

use crate::support::vilcap_cmd;

const BASE: &str = r#"format_version = 1
name = "faults"
rig = "sim"
seed = 3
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
views_deg = [[-20.0, 0.0], [20.0, 10.0]]
"#;

fn replace(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "fixture edit {from:?} does not apply");
    BASE.replacen(from, to, 1)
}

fn cases() -> Vec<(&'static str, String, Option<&'static str>)> {
    vec![
        ("toml-syntax", replace("seed = 3", "seed = = 3"), None),
        ("unknown-key", replace("seed = 3", "seed = 3\ncolour = 1"), None),
        ("wrong-type", replace("seed = 3", "seed = \"three\""), None),
        ("missing-required-key", replace("seed = 3\n", ""), None),
        ("unit-less-key", replace("settle_secs = 0.1", "settle = 0.1"), None),
        ("wrong-unit-key", replace("settle_secs = 0.1", "settle_ms = 100"), None),
        ("beyond-a-device-limit", replace("[20.0, 10.0]", "[20.0, 45.0]"), None),
        (
            "cross-field-contradiction",
            replace("kind = \"views\"\nviews_deg = [[-20.0, 0.0], [20.0, 10.0]]", "kind = \"grid\"\npan_start_deg = 30.0\npan_stop_deg = -30.0\npan_step_deg = 10.0\ntilt_deg = [0.0]"),
            None,
        ),
        ("missing-file", replace("drive = [1.0, 1.0, 1.0]", "image_file = \"no-such-pattern.png\""), None),
        ("rig-hash-mismatch", replace("seed = 3", "seed = 3\nrig_sha256 = \"sha256:0000\""), None),
        ("calibration-hash-mismatch", replace("seed = 3", "seed = 3\ncalibration_sha256 = \"sha256:0000\""), None),
        ("empty-plan", replace("views_deg = [[-20.0, 0.0], [20.0, 10.0]]", "views_deg = []"), None),
        ("duplicate-names", format!("{BASE}\n[[patterns]]\nname = \"white\"\ndrive = [0.0, 0.0, 0.0]\nexposure_secs = 0.01\nweight = -1.0\n"), None),
        ("unknown-camera", replace("seed = 3", "seed = 3\ncameras = [\"cam9\"]"), None),
        ("disk-too-small", BASE.to_string(), Some("1000")),
    ]
}

#[test]
fn every_malformed_sequence_category_gives_one_exact_line_and_its_exit_code() {
    let tmp = tempfile::tempdir().unwrap();
    let mut report = String::new();
    for (name, text, free_bytes) in cases() {
        let path = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let mut cmd = vilcap_cmd(&tmp.path().join("runs"), &["plan", path.to_str().unwrap()]);
        if let Some(free) = free_bytes {
            cmd.env("VILCAP_FREE_BYTES", free);
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(stderr.lines().count(), 1, "{name}: not one line: {stderr}");
        assert!(out.stdout.is_empty(), "{name}: a refused plan prints no plan");
        assert!(!tmp.path().join("runs").exists() || std::fs::read_dir(tmp.path().join("runs")).unwrap().next().is_none());
        report.push_str(&format!("{name} → exit {}\n  {}", out.status.code().unwrap_or(-1), stderr));
    }
    let mut settings = insta::Settings::clone_current();
    settings.add_filter(&regex_escape(tmp.path().to_str().unwrap()), "[TMP]");
    settings.add_filter(&regex_escape(env!("CARGO_MANIFEST_DIR")), "[REPO]");
    settings.add_filter(r"sha256:[0-9a-f]{64}", "sha256:[HASH]");
    settings.bind(|| insta::assert_snapshot!(report));
}

fn regex_escape(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '/' || c == '_' || c == '-' { c.to_string() } else { format!("\\{c}") }).collect()
}
