//! `vilcap report RUN`: the text summary and the PNG plots of a finished dry run.

use crate::support::{only_run, vilcap_cmd};

#[test]
fn a_report_of_the_demo_dry_run_counts_every_pose_and_frame_and_writes_its_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    let out = vilcap_cmd(&runs, &["dry-run"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    // The README's main command renders on the digital twin by default.
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("simulated on the digital twin (rendered camera frames)"), "{said}");
    let run = only_run(&runs);
    let png = tmp.path().join("plots");
    let out = vilcap_cmd(&runs, &["report", run.to_str().unwrap(), "--png", png.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    // Every planned frame was grabbed, or its probe level had nothing to show there.
    let counts = text.lines().find_map(|l| l.strip_prefix("poses 12/12, frames ")).unwrap_or_else(|| panic!("{text}"));
    let (grabbed, rest) = counts.split_once('/').unwrap();
    let planned: usize = rest.split([' ', ',']).next().unwrap().parse().unwrap();
    let not_needed: usize = rest.split_once(" (").map_or(0, |(_, r)| r.split(' ').next().unwrap().parse().unwrap());
    assert_eq!((planned, grabbed.parse::<usize>().unwrap() + not_needed), (60, 60), "{text}");
    assert!(not_needed > 0, "the demo's level 1 is empty where the sun is not in the window: {text}");
    assert!(text.contains("session ended Done"), "{text}");
    // The session's latency measurement, and the lamp factor each pose was divided by.
    assert!(text.contains("projector latency through cam0: 33.3 ms at most over 4 trials (the plan allows 33.3 ms a show)"), "{text}");
    let pose0 = text.lines().find(|l| l.trim_start().starts_with("0 ")).expect("pose 0's row");
    assert!(pose0.trim_end().ends_with("1.0000"), "pose 0 is the lamp's reference: {pose0}");
    for name in ["pose_durations_secs", "pose_mean_values", "frames_per_pose", "saturated_pixels_per_pose", "interruptions_per_pose"] {
        let img = image::open(png.join(format!("{name}.png"))).unwrap_or_else(|e| panic!("{name}: {e}")).to_rgb8();
        // Bars are drawn: some pixels are the bar colour.
        let bars = img.pixels().filter(|p| p.0 == [40, 90, 160]).count();
        if name != "saturated_pixels_per_pose" && name != "interruptions_per_pose" {
            assert!(bars > 100, "{name} has no bars");
        }
    }
}

#[test]
fn a_world_the_twin_cannot_render_is_refused_before_any_run_and_plain_sim_still_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let calib = tmp.path().join("calibration");
    let rig_dir = calib.join("sim");
    std::fs::create_dir_all(&rig_dir).unwrap();
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(repo.join("calibration/sim/rig.toml")).unwrap();
    // Light bouncing inside the object: a path the twin does not render yet.
    let text = text.replace("object_interreflection = false", "object_interreflection = true");
    assert!(text.contains("object_interreflection = true"), "the sim rig names the switch");
    std::fs::write(rig_dir.join("rig.toml"), text).unwrap();
    std::fs::copy(repo.join("calibration/sim/calibration.toml"), rig_dir.join("calibration.toml")).unwrap();
    let seq = tmp.path().join("demo.toml");
    std::fs::copy(repo.join("sequences/demo.toml"), &seq).unwrap();
    let runs = tmp.path().join("runs");

    let out = crate::support::vilcap_cmd_in(&runs, &calib, &["dry-run", seq.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("rig.toml:") && err.contains("object_interreflection") && err.contains("--plain-sim"), "{err}");
    assert!(!runs.exists() || std::fs::read_dir(&runs).unwrap().next().is_none(), "no run folder for refused input");

    let out = crate::support::vilcap_cmd_in(&runs, &calib, &["dry-run", seq.to_str().unwrap(), "--plain-sim"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}
