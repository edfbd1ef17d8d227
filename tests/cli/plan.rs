//! `vilcap plan` on a sequence of view directions, as the README shows it.

use crate::support::vilcap_cmd;

#[test]
fn plan_turns_the_example_directions_into_poses_and_says_which_cannot_be_had() {
    let tmp = tempfile::tempdir().unwrap();
    let seq = concat!(env!("CARGO_MANIFEST_DIR"), "/sequences/directions.toml");
    let out = vilcap_cmd(&tmp.path().join("runs"), &["plan", seq]).output().unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("poses 7,"), "{stdout}");
    assert!(stdout.contains("directions (board frame, toward the camera): 7 of 9 can be had"), "{stdout}");
    assert_eq!(stdout.lines().filter(|l| l.contains("cam0: pan")).count(), 7, "{stdout}");
    assert_eq!(stdout.lines().filter(|l| l.contains("cannot be had: cam0:")).count(), 2, "{stdout}");
    assert!(!tmp.path().join("runs").exists(), "plan touches nothing");
}

/// The README's multiplexed example: planned as frame slots, then dry-run on the twin
/// with each pose's design chosen, recorded and reported.
#[test]
fn the_multiplexed_example_plans_its_slots_and_its_dry_run_reports_each_poses_design() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    let seq = concat!(env!("CARGO_MANIFEST_DIR"), "/sequences/multiplexed.toml");
    let out = vilcap_cmd(&runs, &["plan", seq]).output().unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("poses 3, steps 156, moves 6, frames 48"), "{stdout}");
    assert!(stdout.contains("multiplexed: 2 × 2 regions, 16 frames per pose and camera (2 black at least), exposures up to 0.3 s, design chosen per pose"), "{stdout}");
    let out = vilcap_cmd(&runs, &["dry-run", seq]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run = std::fs::read_dir(&runs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("multiplexed-")))
        .expect("a run folder");
    let out = vilcap_cmd(&runs, &["report", run.to_str().unwrap()]).output().unwrap();
    let report = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success(), "{report}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(report.contains("multiplexing designs"), "{report}");
    assert_eq!(report.lines().filter(|l| l.contains("(chosen)")).count(), 3, "{report}");
}
