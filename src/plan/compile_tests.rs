//! The compiler's output: the demo's counts, the schedule, and that the engine's
//! `expand_pose` is the compiler's own expansion.

use super::test_fixture::{base_with, Fixture, BASE};
use super::*;
use vilcap_api::{move_duration_secs, ClockTime, MoveCommand, PanTiltPosition};

fn demo(dry_run: bool) -> Plan {
    let seq = SequenceSource::embedded_demo();
    let opts = CompileOptions { dry_run, calibration_root: "/nonexistent".into() };
    let rig = resolve_rig(&seq, &opts).expect("the embedded demo names the embedded sim rig");
    compile(&seq, &rig, &opts).expect("the demo compiles")
}

fn fixed_poses(plan: &Plan) -> Vec<&PlannedPose> {
    plan.segments
        .iter()
        .flat_map(|s| match s {
            Segment::Fixed { poses } => poses.iter().collect::<Vec<_>>(),
            Segment::Adaptive { .. } => vec![],
        })
        .collect()
}

#[test]
fn the_demo_compiles_to_ten_grid_and_two_adaptive_poses() {
    let plan = demo(true);
    assert_eq!(plan.rig_name, "sim");
    assert_eq!(plan.sequence_source, "embedded:sequences/demo.toml");
    assert_eq!(fixed_poses(&plan).len(), 10);
    assert!(matches!(plan.segments[1], Segment::Adaptive { count: 2, ref candidates, .. } if candidates.len() == 4));
    let t = &plan.totals;
    assert_eq!((t.poses, t.moves, t.frames), (12, 24, 60), "12 poses × 1 camera × 5 patterns");
    // Per pose: 2 moves, settle, 5 × (show, expose, grab), checkpoint.
    assert_eq!(t.steps, 12 * 19);
    // Three probe levels and two black frames whose weights cancel them.
    assert_eq!(plan.patterns.iter().filter_map(|p| p.probe_level).collect::<Vec<_>>(), vec![-1, 0, 1]);
    assert!(plan.patterns.iter().map(|p| p.weight).sum::<f64>().abs() < 1e-9);
    assert_eq!(plan.probe.as_ref().map(|p| p.source.as_str()), Some("sky"));
    assert!(!plan.keep_raw_frames, "a dry run drops raw frames by default");
    assert!(demo(false).keep_raw_frames, "a real capture keeps them");
    // Pose results (12 × 160×120×3×4) and their previews (12 × 160×120×3), plus
    // (60 + 12 + 12 + 16) journal documents.
    assert_eq!(t.disk_bytes, 12 * 160 * 120 * 3 * 4 + 12 * 160 * 120 * 3 + (60 + 12 + 12 + 16) * 2048);
    assert_eq!(demo(false).totals.disk_bytes, t.disk_bytes + 60 * 160 * 120 * 4, "plus mono raw frames");
    let grid_pans: Vec<f64> = fixed_poses(&plan).iter().take(5).map(|p| p.view.pan_rad.to_degrees().round()).collect();
    assert_eq!(grid_pans, [-90.0, -45.0, 0.0, 45.0, 90.0], "stop is inclusive");
    assert!((fixed_poses(&plan)[5].view.tilt_rad.to_degrees() - 20.0).abs() < 1e-9, "second tilt row");
}

/// The schedule recomputed from the steps alone, as a simulator would run them:
/// each Final move must begin exactly at its pose's planned `start`.
#[test]
fn start_times_increase_and_equal_the_cumulative_schedule() {
    let plan = demo(true);
    let template = &plan.template;
    let mut at = PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }; // the sim rig parks at (0, 0)
    let mut t_secs = 0.0f64;
    let mut last_start = None;
    for pose in fixed_poses(&plan) {
        let mut final_began = None;
        for step in &pose.steps {
            let secs = match step {
                Step::Move { pan_rad, tilt_rad, speed_rad_per_sec, accel_rad_per_sec2, purpose } => {
                    if *purpose == MovePurpose::Final {
                        final_began = Some(t_secs);
                    }
                    let cmd = MoveCommand { pan_rad: *pan_rad, tilt_rad: *tilt_rad, speed_rad_per_sec: *speed_rad_per_sec, accel_rad_per_sec2: *accel_rad_per_sec2 };
                    let d = move_duration_secs(at, &cmd);
                    at = PanTiltPosition { pan_rad: *pan_rad, tilt_rad: *tilt_rad };
                    d
                }
                Step::Settle { secs } => *secs,
                Step::ShowPattern { .. } => 2.0 / 60.0,
                Step::Grab { pattern, .. } => plan.patterns[*pattern].exposure_secs + 0.03,
                Step::Expose { .. } | Step::Checkpoint => 0.0,
            };
            t_secs += secs;
        }
        let began = final_began.expect("every pose has a final move");
        // Start times are whole nanoseconds; the float walk differs by rounding only.
        assert!((pose.start.secs_f64() - began).abs() < 1e-8, "pose {}: planned {} walked {began}", pose.index, pose.start.secs_f64());
        if let Some(prev) = last_start {
            assert!(pose.start > prev, "pose {} does not start after the previous one", pose.index);
        }
        last_start = Some(pose.start);
    }
    assert_eq!(template.readout_secs, vec![0.03]);
    assert!((template.projector_latency_secs - 2.0 / 60.0).abs() < 1e-15);
    // The adaptive poses come after the last fixed one: the ETA must exceed it.
    assert!(plan.totals.eta_secs > t_secs + 1.0, "eta {} vs fixed end {t_secs}", plan.totals.eta_secs);
}

#[test]
fn the_eta_of_fixed_poses_is_the_end_of_the_last_checkpoint() {
    let text = &BASE[..BASE.rfind("[[segments]]").expect("adaptive segment")];
    let plan = Fixture::new().compile(text, true).expect("compiles");
    let poses = fixed_poses(&plan);
    let last = poses.last().expect("poses");
    let end = last.start.plus_secs(pose_body_secs(&plan.template, &plan.patterns, last.view));
    assert_eq!(ClockTime::from_secs_f64(plan.totals.eta_secs), end);
    assert!(!summary(&plan).contains("upper bound"), "no adaptive poses, no bound");
}

#[test]
fn the_first_pose_starts_after_the_approach_from_park() {
    let plan = demo(true);
    let first = fixed_poses(&plan)[0];
    let park = View { pan_rad: 0.0, tilt_rad: 0.0 };
    assert_eq!(first.start, ClockTime::ZERO.plus_secs(approach_secs(&plan.template, park, first.view)));
    assert!(first.start > ClockTime::ZERO, "pan -90° is a real move from park");
}

#[test]
fn expand_pose_gives_the_compilers_steps_for_a_fixed_pose() {
    let plan = demo(true);
    for pose in fixed_poses(&plan) {
        let again = expand_pose(&plan.template, &plan.patterns, pose.index, pose.view, pose.start);
        assert_eq!(&again, pose);
    }
}

#[test]
fn a_pose_has_its_steps_in_order_with_frame_codes_counting_shows() {
    let plan = demo(true);
    let pose = fixed_poses(&plan)[3];
    let b = plan.template.backlash_approach_rad;
    let s = &pose.steps;
    assert!(matches!(s[0], Step::Move { purpose: MovePurpose::Approach, pan_rad, tilt_rad, .. }
        if (pan_rad - (pose.view.pan_rad - b)).abs() < 1e-12 && (tilt_rad - (pose.view.tilt_rad - b)).abs() < 1e-12));
    assert!(matches!(s[1], Step::Move { purpose: MovePurpose::Final, pan_rad, .. } if pan_rad == pose.view.pan_rad));
    assert_eq!(s[2], Step::Settle { secs: 0.25 });
    // One camera, five patterns: pose 3's first show is the plan's 16th.
    assert_eq!(s[3], Step::ShowPattern { pattern: 0, frame_code: 15 });
    assert_eq!(s[4], Step::Expose { camera: "cam0".into(), exposure_secs: 0.3, gain_db: 0.0 });
    assert_eq!(s[5], Step::Grab { camera: "cam0".into(), pattern: 0 });
    assert_eq!(s[6], Step::ShowPattern { pattern: 1, frame_code: 16 });
    assert_eq!(s.last(), Some(&Step::Checkpoint));
    assert_eq!(s.len(), 19);
    // Moves use the sequence's 45 °/s and 90 °/s², in radians.
    assert!(matches!(s[0], Step::Move { speed_rad_per_sec, accel_rad_per_sec2, .. }
        if (speed_rad_per_sec - 45f64.to_radians()).abs() < 1e-12 && (accel_rad_per_sec2 - 90f64.to_radians()).abs() < 1e-12));
}

#[test]
fn keep_raw_frames_in_the_sequence_overrides_the_default() {
    let fx = Fixture::new();
    let text = base_with("seed = 7\n", "seed = 7\nkeep_raw_frames = false\n");
    assert!(!fx.compile(&text, false).expect("compiles").keep_raw_frames);
    let text = base_with("seed = 7\n", "seed = 7\nkeep_raw_frames = true\n");
    assert!(fx.compile(&text, true).expect("compiles").keep_raw_frames);
}

#[test]
fn the_sequence_hash_and_pins_that_match_are_accepted() {
    let fx = Fixture::new();
    let plan = fx.compile(BASE, true).expect("compiles");
    assert_eq!(plan.sequence_sha256, vilcap_scene::ContentHash::of(BASE.as_bytes()));
    let pinned = base_with("seed = 7\n", &format!("seed = 7\nrig_sha256 = \"{}\"\ncalibration_sha256 = \"{}\"\n", plan.rig_sha256, plan.calibration_sha256));
    assert!(fx.compile(&pinned, true).is_ok(), "correct pins pass");
}

#[test]
fn the_summary_lists_totals_poses_and_candidates() {
    let plan = demo(true);
    let text = summary(&plan);
    assert!(text.contains("ETA is an upper bound for adaptive poses"), "{text}");
    assert_eq!(text.lines().filter(|l| l.starts_with("pose ")).count(), 10, "one line per fixed pose");
    assert_eq!(text.lines().filter(|l| l.trim_start().starts_with("candidate")).count(), 4);
    let mut settings = insta::Settings::clone_current();
    settings.add_filter(r"sha256:[0-9a-f]{64}", "sha256:[HASH]");
    settings.bind(|| insta::assert_snapshot!("demo_summary", text));
}

#[test]
fn free_bytes_measures_the_nearest_existing_ancestor() {
    let fx = Fixture::new();
    let free = free_bytes(&fx.path().join("runs/not/yet")).expect("statvfs");
    assert!(free > 0, "a writable temp folder has some free space");
    assert!(free_bytes(std::path::Path::new("no/such/relative/runs")).is_ok(), "falls back to the current folder");
    assert_eq!(human_bytes(123456), "120.6 KiB");
    assert_eq!(human_bytes(1000), "1000 B");
}

const DIRECTIONS: &str = include_str!("../../sequences/directions.toml");

/// Directions in the board frame are planned into poses on the rig's world: the ring at
/// 40° except the azimuth the pan limit forbids, and the low view the tags forbid; each
/// pose is the planner's, and `vilcap plan` says which cannot be had and why.
#[test]
fn directions_are_planned_into_poses_and_the_ones_that_cannot_be_had_say_why() {
    let f = Fixture::new();
    let plan = f.compile(DIRECTIONS, true).unwrap();
    assert_eq!(plan.directions.len(), 9);
    let had: Vec<usize> = plan.directions.iter().filter(|d| !d.shots.is_empty()).map(|d| d.direction).collect();
    assert_eq!(had, vec![0, 1, 2, 3, 4, 5, 7]);
    assert_eq!(plan.totals.poses, 7);
    let poses = fixed_poses(&plan);
    for (pose, d) in poses.iter().zip(plan.directions.iter().filter(|d| !d.shots.is_empty())) {
        let shot = &d.shots[0];
        assert!((pose.view.pan_rad.to_degrees() - shot.pan_deg).abs() < 1e-9 && (pose.view.tilt_rad.to_degrees() - shot.tilt_deg).abs() < 1e-9);
        assert!(shot.residual_deg < 0.1 && shot.window_sr > 0.5, "{shot:?}");
    }
    // Mirror-image directions about the board's y axis take mirror-image pans.
    let pan = |i: usize| plan.directions[i].shots[0].pan_deg;
    assert!((pan(1) + pan(3)).abs() < 0.1, "{} {}", pan(1), pan(3));
    let why = |i: usize| plan.directions[i].refused.iter().map(|(_, r)| r.clone()).collect::<Vec<_>>().join("; ");
    assert!(why(6).contains("pan maximum (pan_max_deg)"), "{}", why(6));
    assert!(why(8).contains("no pan/tilt of this unit"), "{}", why(8));
    let text = summary(&plan);
    assert!(text.contains("directions (board frame, toward the camera): 7 of 9 can be had"), "{text}");
    assert!(text.contains("direction   6  azimuth  270.000°  elevation  40.000°  cannot be had: cam0: no pose"), "{text}");
}

#[test]
fn a_directions_segment_is_refused_without_a_world_or_with_no_direction_it_can_have() {
    let f = Fixture::new();
    // Only views no pose can give: the segment is an error naming each reason.
    let text = DIRECTIONS.replacen("[[0.0, 40.0], [45.0, 40.0], [90.0, 40.0], [135.0, 40.0], [180.0, 40.0], [225.0, 40.0], [270.0, 40.0], [315.0, 40.0], [0.0, 5.0]]", "[[270.0, 40.0], [0.0, 5.0]]", 1);
    let e = f.error(&text).to_string();
    assert!(e.contains("segments[0].directions_deg") && e.contains("no direction can be had") && e.contains("pan maximum"), "{e}");
    let e = f.error(&DIRECTIONS.replacen("[0.0, 5.0]]", "[0.0, 95.0]]", 1)).to_string();
    assert!(e.contains("direction 8: [0, 95]"), "{e}");
    // The rig without its [world]: planning needs the geometry.
    let rig_path = f.path().join("sim/rig.toml");
    let rig = std::fs::read_to_string(&rig_path).unwrap();
    let (head, tail) = rig.split_at(rig.find("\n[world]").unwrap());
    let sync = tail.find("\n[sync]").unwrap();
    std::fs::write(&rig_path, format!("{head}{}", &tail[sync..])).unwrap();
    let e = f.error(DIRECTIONS).to_string();
    assert!(e.contains("segments[0].kind") && e.contains("has no [world]") && e.contains("`views` segment"), "{e}");
}
