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
