//! A multiplexed capture on the twin: each pose's design is chosen from the predicted
//! light of its (region, level) pairs, and its `H` is the same image as the plain
//! per-level capture's — the object under the probe — within their noise.

use crate::support::plan_from_text;
use vilcap::records::{read_exr_channels, read_journal, Document, EventData, ExitStatus};
use vilcap::runner::{start_run, DrySimulator, RunOptions};

const VIEWS: &str = "[[segments]]\nkind = \"views\"\nviews_deg = [[0.0, 20.0], [-45.0, 0.0]]\n";

fn head(name: &str) -> String {
    format!("format_version = 1\nname = \"{name}\"\nrig = \"sim\"\nseed = 31\nsettle_secs = 0.25\nspeed_deg_per_sec = 45.0\naccel_deg_per_sec2 = 90.0\n\n[probe]\nsource = \"sky\"\nlevels = [-1, 1]\nlatlong_width_px = 256\n\n")
}

/// The demo's per-level patterns: one region, each level its own exposure.
fn per_level() -> String {
    let mut s = head("per-level");
    for (name, level, exposure, weight) in [("level -1", Some(-1), 0.3, 0.1), ("level 0", Some(0), 0.03, 1.0), ("level 1", Some(1), 1.0, 10.0), ("black 1", None, 1.0, -5.55), ("black 2", None, 1.0, -5.55)] {
        s += &format!("[[patterns]]\nname = \"{name}\"\nexposure_secs = {exposure}\nweight = {weight}\n");
        s += &match level {
            Some(l) => format!("probe_level = {l}\n\n"),
            None => "drive = [0.0, 0.0, 0.0]\n\n".into(),
        };
    }
    s + VIEWS
}

fn multiplexed(design: &str) -> String {
    head("multiplexed") + &format!("[multiplex]\nregions = [2, 2]\nframes = 16\nexposure_secs = 1.0\ndesign = \"{design}\"\n\n") + VIEWS
}

/// Per pose: (H, variance, valid) of camera 0.
fn pose_images(run: &vilcap::records::RunDir, poses: usize) -> Vec<(Vec<f32>, Vec<f32>, Vec<f32>)> {
    (0..poses)
        .map(|i| {
            let exr = read_exr_channels(&run.abs(&run.pose_result_rel_path(i, "cam0"))).unwrap();
            let ch = |n: &str| exr.channel(n).unwrap_or_else(|| panic!("channel {n} in {:?}", exr.channels.iter().map(|c| &c.0).collect::<Vec<_>>())).to_vec();
            (ch("H"), ch("variance"), ch("valid"))
        })
        .collect()
}

#[test]
fn a_chosen_design_makes_the_per_level_captures_h_within_its_noise() {
    same_h_as_per_level("chosen");
}

#[test]
fn a_named_design_is_taken_at_every_pose_and_makes_the_same_h() {
    same_h_as_per_level("all-regions");
}

fn same_h_as_per_level(design: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let (plain_plan, rig) = plan_from_text(tmp.path(), "per-level", &per_level());
    let (plan, _) = plan_from_text(tmp.path(), "multiplexed", &multiplexed(design));
    assert_eq!(plan.patterns.len(), 16, "the plan holds the frame slots");
    let reference = start_run(&plain_plan, &rig, &tmp.path().join("per-level"), true, RunOptions::default()).unwrap();
    let run = start_run(&plan, &rig, &tmp.path().join("multiplexed"), true, RunOptions::default()).unwrap();
    assert_eq!((run.outcome.exit, run.simulator), (ExitStatus::Done, Some(DrySimulator::Twin)), "{}", run.outcome.reason);
    assert_eq!(reference.outcome.exit, ExitStatus::Done);

    // Each pose records its design: the chooser's, the lowest predicted var(H) of
    // every candidate, and weights that cancel the black.
    let journal = read_journal(&run.run.journal_path()).unwrap();
    let designs: Vec<_> = journal
        .docs
        .iter()
        .filter_map(|d| match d {
            Document::Event(e) => match &e.data {
                EventData::PoseResult { multiplex, .. } => multiplex.clone(),
                _ => None,
            },
            _ => None,
        })
        .collect();
    assert_eq!(designs.len(), plan.totals.poses);
    for d in &designs {
        assert!(d.levels_of_frames.len() == 16 && d.weights.len() == 16 && d.exposures_secs.len() == 16);
        assert_eq!(d.chosen, design == "chosen");
        if !d.chosen {
            assert_eq!(d.kind, design.replace('-', "_"));
        }
        // Every exposure is the plan's at most; a frame predicted to saturate is shorter.
        assert!(d.exposures_secs.iter().all(|e| *e > 0.0 && *e <= 1.0), "{:?}", d.exposures_secs);
        let best = d.ranking.iter().filter_map(|(_, v)| *v).fold(f64::INFINITY, f64::min);
        assert_eq!(d.predicted_var_h_e2_per_s2, best, "{:?}", d.ranking);
        assert!(!d.chosen || d.ranking.len() >= 2, "more than one candidate could make H: {:?}", d.ranking);
        let sum: f64 = d.weights.iter().sum();
        assert!(sum.abs() < 1e-9, "weights sum to {sum}");
    }

    // H agrees with the per-level capture's where both are valid, within their noise.
    let (a, b) = (pose_images(&reference.run, plan.totals.poses), pose_images(&run.run, plan.totals.poses));
    for (pose, ((ha, va, ma), (hb, vb, mb))) in a.iter().zip(&b).enumerate() {
        // The object's pixels: valid in both, their mean well above their joint noise
        // (a rule symmetric in the two, so it does not bias one sum against the other).
        let both: Vec<usize> = (0..ha.len()).filter(|&i| ma[i] > 0.5 && mb[i] > 0.5 && ha[i] + hb[i] > 6.0 * (va[i] + vb[i]).max(0.0).sqrt()).collect();
        assert!(both.len() > 500, "pose {pose}: {} pixels valid in both", both.len());
        let z2 = both.iter().map(|&i| f64::from(ha[i] - hb[i]).powi(2) / f64::from(va[i] + vb[i]).max(1e-12)).sum::<f64>() / both.len() as f64;
        let (sa, sb) = (both.iter().map(|&i| f64::from(ha[i])).sum::<f64>(), both.iter().map(|&i| f64::from(hb[i])).sum::<f64>());
        eprintln!("pose {pose}: {} pixels, mean z² {z2:.3}, sum ratio {:.4}", both.len(), sb / sa);
        assert!((sb / sa - 1.0).abs() < 0.02, "pose {pose}: the multiplexed H sums to {:.4} of the per-level one", sb / sa);
        assert!(z2 < 1.5, "pose {pose}: mean squared difference {z2:.3} of the two images' variances");
    }
}

/// A multiplexed run paused after its first pose and resumed chooses the same designs and
/// leaves the same records as an uninterrupted one.
#[test]
fn a_paused_and_resumed_multiplexed_run_equals_an_uninterrupted_one() {
    use crate::support::{act_at, retry_busy, tree_hashes};
    use std::sync::atomic::AtomicUsize;
    use std::sync::Arc;
    use vilcap::engine::{ControlAction, ControlRequest, ObserverAction, PauseBehavior};
    use vilcap::records::{comparable_records, RunDir};
    use vilcap::runner::resume_run;

    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = plan_from_text(tmp.path(), "multiplexed", &multiplexed("chosen"));
    let straight = start_run(&plan, &rig, &tmp.path().join("straight"), true, RunOptions::default()).unwrap();
    assert_eq!(straight.outcome.exit, ExitStatus::Done, "{}", straight.outcome.reason);
    // A pose is about 55 observations (moves, settle, 16 × show, expose, grab,
    // checkpoint); a pause asked in the first takes effect at its checkpoint.
    let seen = Arc::new(AtomicUsize::new(0));
    let pause = || ObserverAction::Request(ControlRequest::new(ControlAction::Pause, "test"));
    let opts = RunOptions { observer: Some(act_at(20, seen.clone(), pause)), pause: PauseBehavior::Exit, ..RunOptions::default() };
    let first = start_run(&plan, &rig, &tmp.path().join("paused"), true, opts).unwrap();
    assert_eq!(first.outcome.exit, ExitStatus::Paused, "{}", first.outcome.reason);
    assert!(first.outcome.poses_done < plan.totals.poses);
    let resumed = retry_busy(|| resume_run(&first.run, RunOptions::default())).unwrap();
    assert_eq!(resumed.outcome.exit, ExitStatus::Done, "{}", resumed.outcome.reason);
    let run = RunDir::open(&first.run.path).unwrap();
    assert_eq!(comparable_records(&run).unwrap(), comparable_records(&straight.run).unwrap());
    assert_eq!(tree_hashes(&run.path.join("poses")), tree_hashes(&straight.run.path.join("poses")), "pose results bit for bit");
}
