//! Projector–camera sync on the twin: the projector's latency measured and journaled at
//! bring-up, a frame that still shows the previous pattern caught by its frame code and
//! grabbed again (never averaged in), and a frame late beyond the re-grabs failing its
//! pose.

use crate::support::two_poses_plan;
use std::sync::{Arc, Mutex};
use vilcap::engine::{Observation, ObserverAction};
use vilcap::records::{read_exr_channels, read_journal, Document, EventData, ExitStatus, RunDir};
use vilcap::runner::{start_run, DrySimulator, RunOptions};
use vilcap_api::SimProjectorControl;

type Faults = Arc<Mutex<Option<Arc<dyn SimProjectorControl>>>>;

/// Twin run options whose observer makes the projector's next frame late by
/// `late_by_secs` once pose 0's step `at_step` is done (`None`: from the very start,
/// before the latency measurement's first frame).
fn late_once(at_step: Option<usize>, late_by_secs: f64) -> RunOptions {
    let faults: Faults = Arc::new(Mutex::new(None));
    let hooked = faults.clone();
    let on_sim_devices = Box::new(move |h: &vilcap_sim::SimHandles| {
        let f = h.projector_faults.clone().expect("the twin's projector can be late");
        if at_step.is_none() {
            f.make_next_frames_late(1, late_by_secs);
        }
        *hooked.lock().unwrap() = Some(f);
    });
    let observer = Box::new(move |o: &Observation<'_>| {
        if let (Observation::StepDone { pose: 0, step }, Some(at)) = (o, at_step) {
            if *step == at {
                if let Some(f) = faults.lock().unwrap().as_ref() {
                    f.make_next_frames_late(1, late_by_secs);
                }
            }
        }
        ObserverAction::Continue
    });
    RunOptions { dry_simulator: Some(DrySimulator::Twin), on_sim_devices: Some(on_sim_devices), observer: Some(observer), ..RunOptions::default() }
}

fn docs(run: &RunDir) -> Vec<Document> {
    read_journal(&run.journal_path()).unwrap().committed().to_vec()
}

fn rejected(docs: &[Document]) -> Vec<(usize, String, usize, u32, u32)> {
    docs.iter()
        .filter_map(|d| match d {
            Document::Event(e) => match &e.data {
                EventData::RejectedFrame { camera, pattern, expected_code, seen_code, verdict, .. } => {
                    assert_eq!(camera, "cam0");
                    Some((e.pose_index, verdict.clone(), *pattern, *expected_code, *seen_code))
                }
                _ => None,
            },
            _ => None,
        })
        .collect()
}

fn frames(docs: &[Document]) -> usize {
    docs.iter().filter(|d| matches!(d, Document::Event(e) if matches!(e.data, EventData::Frame { .. }))).count()
}

/// Mean of pose 0's `H` over its valid pixels.
fn pose0_mean(run: &RunDir) -> f64 {
    let exr = read_exr_channels(&run.abs(&run.pose_result_rel_path(0, "cam0"))).unwrap();
    let (h, valid) = (exr.channel("H").unwrap(), exr.channel("valid").unwrap());
    let (s, n) = h.iter().zip(valid).filter(|(_, v)| **v > 0.5).fold((0.0, 0usize), |(s, n), (h, _)| (s + *h as f64, n + 1));
    s / n as f64
}

#[test]
fn each_session_measures_the_projector_latency_and_journals_it() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let clean = start_run(&plan, &rig, &tmp.path().join("clean"), true, late_once(Some(usize::MAX), 0.0)).unwrap();
    assert_eq!(clean.outcome.exit, ExitStatus::Done, "{}", clean.outcome.reason);
    let latencies: Vec<_> = docs(&clean.run).into_iter().filter_map(|d| if let Document::Latency(l) = d { Some(l) } else { None }).collect();
    assert_eq!(latencies.len(), 1);
    // The sim rig's projector: 2 refreshes at 60 Hz from submit to light.
    let l = &latencies[0];
    assert_eq!(l.trials_secs.len(), 4);
    for t in &l.trials_secs {
        assert!((t - 2.0 / 60.0).abs() < 1e-6, "trial {t} s");
    }
    assert!((l.planned_secs - 2.0 / 60.0).abs() < 1e-12);

    // The first frame 100 ms late on the screen: the measurement sees it.
    let late = start_run(&plan, &rig, &tmp.path().join("late"), true, late_once(None, 0.1)).unwrap();
    assert_eq!(late.outcome.exit, ExitStatus::Done, "{}", late.outcome.reason);
    let l = docs(&late.run).into_iter().find_map(|d| if let Document::Latency(l) = d { Some(l) } else { None }).unwrap();
    assert!(l.trials_secs[0] >= 2.0 / 60.0 + 0.1 && l.trials_secs[0] < 2.0 / 60.0 + 0.1 + 0.05, "{:?}", l.trials_secs);
    assert!((l.max_secs - l.trials_secs[0]).abs() < 1e-12);
    assert!((l.trials_secs[1] - 2.0 / 60.0).abs() < 1e-6);
}

#[test]
fn a_frame_still_showing_the_previous_pattern_is_caught_and_grabbed_again() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    // Pose 0: step 5 grabs the white pattern, step 6 shows black. Black reaches the
    // screen 20 ms late, after the 10 ms exposure that follows the show.
    let clean = start_run(&plan, &rig, &tmp.path().join("clean"), true, late_once(Some(usize::MAX), 0.0)).unwrap();
    let late = start_run(&plan, &rig, &tmp.path().join("late"), true, late_once(Some(5), 0.02)).unwrap();
    assert_eq!(late.outcome.exit, ExitStatus::Done, "{}", late.outcome.reason);
    let (clean_docs, late_docs) = (docs(&clean.run), docs(&late.run));
    assert!(rejected(&clean_docs).is_empty());
    // Pose 0 shows the plan's codes 0 (white) and 1 (black): the late frame read 0.
    assert_eq!(rejected(&late_docs), vec![(0, "late".to_string(), 1, 1, 0)]);
    // Only the good frame went into the pose: as many frames as planned, and pose 0's
    // result is the clean run's (white − black), not white − white ≈ 0.
    assert_eq!(frames(&late_docs), frames(&clean_docs));
    let (m_clean, m_late) = (pose0_mean(&clean.run), pose0_mean(&late.run));
    assert!(m_clean > 0.0 && (m_late - m_clean).abs() < 0.02 * m_clean, "pose 0 mean: clean {m_clean}, late {m_late}");
}

#[test]
fn a_frame_late_beyond_every_regrab_fails_its_pose_and_is_not_used() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let late = start_run(&plan, &rig, &tmp.path().join("late"), true, late_once(Some(5), 1.0)).unwrap();
    assert_eq!(late.outcome.exit, ExitStatus::Failed);
    assert!(late.outcome.reason.contains("did not show its frame code"), "{}", late.outcome.reason);
    assert!(late.outcome.reason.contains("latency_frames"), "the reason says what to check: {}", late.outcome.reason);
    // Pose 0 was never committed.
    assert!(!docs(&late.run).iter().any(|d| matches!(d, Document::Checkpoint(c) if c.pose_index == 0)));
}

#[test]
fn a_saturating_frame_is_grabbed_again_at_a_shorter_exposure() {
    let tmp = tempfile::tempdir().unwrap();
    // White for 0.1 s at 12 dB: the object's up to 19 000 e⁻ clip at the sensor's
    // 8 000 e⁻ full well, which this gain puts past the 12-bit converter's top code.
    let text = crate::support::TWO_POSES.replacen("exposure_secs = 0.01\nweight = 1.0", "exposure_secs = 0.1\ngain_db = 12.0\nweight = 1.0", 1);
    assert_ne!(text, crate::support::TWO_POSES);
    let (plan, rig) = crate::support::plan_from_text(tmp.path(), "bright", &text);
    let r = start_run(&plan, &rig, &tmp.path().join("run"), true, crate::support::plain()).unwrap();
    assert_eq!(r.outcome.exit, ExitStatus::Done, "{}", r.outcome.reason);
    let docs = docs(&r.run);
    let saturated: Vec<f64> = docs
        .iter()
        .filter_map(|d| match d {
            Document::Event(e) => match &e.data {
                EventData::RejectedFrame { verdict, exposure_secs, pattern: 0, .. } if verdict == "saturated" => Some(*exposure_secs),
                _ => None,
            },
            _ => None,
        })
        .collect();
    // Every pose's white frame twice: at the planned 0.1 s, and still at 0.025 s.
    assert_eq!(saturated, [0.1, 0.025].repeat(plan.totals.poses));
    for d in &docs {
        if let Document::Event(e) = d {
            match &e.data {
                // The frames used: white at a sixteenth of the exposure, nothing saturated.
                EventData::Frame { pattern: 0, exposure_secs, saturated_pixels, .. } => {
                    assert_eq!((*exposure_secs, *saturated_pixels), (0.1 / 16.0, 0));
                }
                EventData::Frame { pattern: 1, exposure_secs, .. } => assert_eq!(*exposure_secs, 0.01),
                _ => {}
            }
        }
    }
}

/// The two-pose plan on a copy of the sim rig whose lamp warms up from half brightness
/// with a 4 s time constant over the run.
fn warming_rig_plan(dir: &std::path::Path, warmup_secs: f64) -> (vilcap::plan::Plan, vilcap_scene::LoadedRig) {
    let cal = dir.join("calibration").join("sim");
    std::fs::create_dir_all(&cal).unwrap();
    let repo = crate::support::repo_root().join("calibration").join("sim");
    std::fs::copy(repo.join("calibration.toml"), cal.join("calibration.toml")).unwrap();
    let rig = std::fs::read_to_string(repo.join("rig.toml")).unwrap();
    assert!(rig.contains("\n[world]\n"));
    let rig = rig.replacen("\n[world]\n", "\n[world]\nlamp_warmup_secs = 4.0\nlamp_warmup_start_fraction = 0.5\n", 1);
    let rig = rig.replacen("latency_frames = 2\n", &format!("latency_frames = 2\nwarmup_secs = {warmup_secs:?}\n"), 1);
    std::fs::write(cal.join("rig.toml"), rig).unwrap();
    let path = dir.join("two-poses.toml");
    std::fs::write(&path, crate::support::TWO_POSES).unwrap();
    let seq = vilcap::plan::SequenceSource::load(&path).unwrap();
    let opts = vilcap::plan::CompileOptions { dry_run: true, calibration_root: dir.join("calibration") };
    let rig = vilcap::plan::resolve_rig(&seq, &opts).unwrap();
    (vilcap::plan::compile(&seq, &rig, &opts).unwrap(), rig)
}

/// Per pose: the lamp factor `H` was divided by, and `H`'s mean.
fn lamp_and_means(run: &RunDir) -> Vec<(Option<f64>, f64)> {
    docs(run)
        .iter()
        .filter_map(|d| match d {
            Document::Event(e) => match &e.data {
                EventData::PoseResult { lamp_factor, mean_value, .. } => Some((*lamp_factor, *mean_value)),
                _ => None,
            },
            _ => None,
        })
        .collect()
}

#[test]
fn the_witness_card_tracks_a_warming_lamp_and_the_poses_are_corrected_for_it() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let steady = start_run(&plan, &rig, &tmp.path().join("steady"), true, late_once(Some(usize::MAX), 0.0)).unwrap();
    let (wplan, wrig) = warming_rig_plan(&tmp.path().join("warming"), 0.0);
    let warming = start_run(&wplan, &wrig, &tmp.path().join("warming-run"), true, late_once(Some(usize::MAX), 0.0)).unwrap();
    assert_eq!((steady.outcome.exit, warming.outcome.exit), (ExitStatus::Done, ExitStatus::Done), "{} / {}", steady.outcome.reason, warming.outcome.reason);
    let (s, w) = (lamp_and_means(&steady.run), lamp_and_means(&warming.run));
    assert_eq!((s.len(), w.len()), (3, 3));
    // The steady lamp: every factor 1 within the card's noise (8 lit cores of 4 × 4
    // pixels at ~1000 e⁻ each: about 0.3 % a pose, 0.4 % for a ratio of two).
    for (f, _) in &s {
        assert!((f.expect("a card rate every pose") - 1.0).abs() < 0.015, "{s:?}");
    }
    // The warming lamp: pose 0 is the reference; later poses saw a brighter lamp.
    assert_eq!(w[0].0, Some(1.0));
    assert!(w[1].0.unwrap() > 1.1 && w[2].0.unwrap() > w[1].0.unwrap(), "{w:?}");
    // Corrected, the poses keep the steady run's proportions (to the card's noise),
    // though the warming lamp lit pose 0 far less.
    for i in 1..3 {
        let (rs, rw) = (s[i].1 / s[0].1, w[i].1 / w[0].1);
        assert!((rw / rs - 1.0).abs() < 0.025, "pose {i}: steady ratio {rs}, warming ratio {rw} ({w:?})");
    }
    assert!(w[0].1 < 0.8 * s[0].1, "the warming lamp's first pose is dimmer: {} vs {}", w[0].1, s[0].1);
}

#[test]
fn a_projector_warmed_up_before_the_first_pose_captures_as_a_steady_one() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let steady = start_run(&plan, &rig, &tmp.path().join("steady"), true, late_once(Some(usize::MAX), 0.0)).unwrap();
    // Five time constants of white first: the lamp is at 1 − 0.5 e⁻⁵ of full.
    let (wplan, wrig) = warming_rig_plan(&tmp.path().join("warmed"), 20.0);
    assert_eq!(wplan.template.warmup_secs, 20.0);
    let first_start = |p: &vilcap::plan::Plan| match &p.segments[0] {
        vilcap::plan::Segment::Fixed { poses } => poses[0].start.secs_f64(),
        _ => unreachable!(),
    };
    assert!((first_start(&wplan) - first_start(&plan) - 20.0).abs() < 1e-9, "the poses start after the warm-up");
    let warmed = start_run(&wplan, &wrig, &tmp.path().join("warmed-run"), true, late_once(Some(usize::MAX), 0.0)).unwrap();
    assert_eq!(warmed.outcome.exit, ExitStatus::Done, "{}", warmed.outcome.reason);
    let (s, w) = (lamp_and_means(&steady.run), lamp_and_means(&warmed.run));
    for i in 0..3 {
        assert!((w[i].0.unwrap() - 1.0).abs() < 0.015, "pose {i}: {w:?}");
        assert!((w[i].1 / s[i].1 - 1.0).abs() < 0.02, "pose {i}: warmed {} vs steady {}", w[i].1, s[i].1);
    }
}
