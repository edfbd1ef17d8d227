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
    assert!(text.contains("poses 12/12, frames 24/24"), "{text}");
    assert!(text.contains("session ended Done"), "{text}");
    for name in ["pose_durations_secs", "pose_mean_values", "frames_per_pose", "saturated_pixels_per_pose", "interruptions_per_pose"] {
        let img = image::open(png.join(format!("{name}.png"))).unwrap_or_else(|e| panic!("{name}: {e}")).to_rgb8();
        // Bars are drawn: some pixels are the bar colour.
        let bars = img.pixels().filter(|p| p.0 == [40, 90, 160]).count();
        if name != "saturated_pixels_per_pose" && name != "interruptions_per_pose" {
            assert!(bars > 100, "{name} has no bars");
        }
    }
}
