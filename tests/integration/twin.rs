//! Dry runs on the digital twin (the sim rig's `[world]`): the demo renders the object,
//! and a resumed run's records equal an uninterrupted one's.

use crate::support::{act_at, demo_plan, retry_busy, tree_hashes, two_poses_plan};
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use vilcap::engine::{ControlAction, ControlRequest, ObserverAction, PauseBehavior};
use vilcap::records::{comparable_records, read_exr_channels, read_journal, Document, ExitStatus, RunDir};
use vilcap::runner::{resume_run, start_run, DrySimulator, RunOptions};
use vilcap_scene::LoadedRig;

/// Pixels surely on the object and surely off it (and off the board under it) in pose
/// `i`'s image: the object's bounding sphere projected through the camera at the pose's
/// view, and each pixel's ray met with the board's plate.
fn object_and_background(rig: &LoadedRig, pan_rad: f64, tilt_rad: f64) -> (Vec<bool>, Vec<bool>) {
    let world = rig.world.as_ref().expect("the sim rig has a world");
    let rw = vilcap::twin_world::rig_world(&rig.rig, world, 4).unwrap();
    let cam = &rw.cameras[0].pinhole;
    let c = world.world_from_board(pan_rad, tilt_rad) * nalgebra::Point3::from(world.object_bounds.centre_m);
    let [u, v] = cam.project([c.x, c.y, c.z]).expect("the object is in front of the camera");
    let dist = (nalgebra::Vector3::from(cam.centre_m()) - c.coords).norm();
    let r_px = cam.fx_px * world.object_bounds.radius_m / dist;
    let (w, h) = (cam.width_px, cam.height_px);
    let mut on = vec![false; (w * h) as usize];
    let mut off = vec![false; (w * h) as usize];
    let world_from_plate = world.world_from_board(pan_rad, tilt_rad) * world.spec.board.board_from_grid();
    let [hw, hh] = world.spec.board.half_extents_m();
    let on_board = |x: u32, y: u32| {
        let Ok(ray) = cam.ray_through_pixel(x as f64, y as f64) else { return false };
        let o = world_from_plate.inverse_transform_point(&nalgebra::Point3::from(ray.origin_m));
        let d = world_from_plate.inverse_transform_vector(&nalgebra::Vector3::from(ray.dir));
        let t = -o.z / d.z;
        let q = o + d * t;
        t > 0.0 && q.x.abs() <= hw * 1.05 && q.y.abs() <= hh * 1.05
    };
    for y in 0..h {
        for x in 0..w {
            let d = ((x as f64 - u).powi(2) + (y as f64 - v).powi(2)).sqrt();
            on[(y * w + x) as usize] = d < 0.5 * r_px;
            off[(y * w + x) as usize] = d > 1.6 * r_px && !on_board(x, y);
        }
    }
    (on, off)
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    s / n.max(1) as f64
}

#[test]
fn the_demo_dry_run_on_the_twin_renders_the_object_in_every_pose_result_and_preview() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = demo_plan();
    let started = std::time::Instant::now();
    let r = start_run(&plan, &rig, tmp.path(), true, RunOptions::default()).unwrap();
    eprintln!("demo dry run on the twin: {:.2} s wall", started.elapsed().as_secs_f64());
    assert_eq!(r.outcome.exit, ExitStatus::Done, "{}", r.outcome.reason);
    assert_eq!(r.simulator, Some(DrySimulator::Twin), "a rig with a [world] dry-runs on the twin by default");
    assert_eq!(r.outcome.poses_done, plan.totals.poses);
    let plan_json = std::fs::read_to_string(r.run.abs("plan.json")).unwrap();
    assert!(plan_json.contains("\"dry_simulator\": \"twin\""), "plan.json records the simulator");
    // Its frames are the built-in sky composed per pose, at three levels.
    assert_eq!(plan.patterns.iter().filter(|p| p.probe_level.is_some()).count(), 3);
    assert!(plan_json.contains("\"probe_level\""), "plan.json keeps the probe patterns");
    let journal = read_journal(&r.run.journal_path()).unwrap();
    let views: Vec<_> = journal.docs.iter().filter_map(|d| if let Document::Checkpoint(c) = d { Some((c.pose_index, c.view)) } else { None }).collect();
    assert_eq!(views.len(), plan.totals.poses);
    for (i, view) in views {
        let (on, off) = object_and_background(&rig, view.pan_rad, view.tilt_rad);
        let exr = read_exr_channels(&r.run.abs(&r.run.pose_result_rel_path(i, "cam0"))).unwrap();
        let h = exr.channel("H").expect("H").to_vec();
        let object: Vec<f64> = h.iter().zip(&on).filter(|(_, m)| **m).map(|(v, _)| *v as f64).collect();
        let background: Vec<f64> = h.iter().zip(&off).filter(|(_, m)| **m).map(|(v, _)| *v as f64).collect();
        assert!(object.len() > 200 && background.len() > 2000, "pose {i}: {} object, {} background pixels", object.len(), background.len());
        // The probe's light minus black is positive on the object, and far above the
        // background's noise.
        let positive = object.iter().filter(|v| **v > 0.0).count();
        assert_eq!(positive, object.len(), "pose {i}: white − black ≤ 0 on {} object pixels", object.len() - positive);
        let (m_obj, m_bg) = (mean(object.iter().copied()), mean(background.iter().copied()));
        let sd_bg = mean(background.iter().map(|v| (v - m_bg).powi(2))).sqrt();
        assert!(m_obj > 10.0 * sd_bg.max(m_bg.abs()), "pose {i}: object {m_obj}, background {m_bg} ± {sd_bg}");
        // And a person sees it: the preview's object is far brighter than its background.
        let png = image::open(r.run.abs(&r.run.preview_rel_path(i, "cam0"))).unwrap().to_luma8();
        let (p_obj, p_bg) = (
            mean(png.pixels().zip(&on).filter(|(_, m)| **m).map(|(p, _)| p.0[0] as f64)),
            mean(png.pixels().zip(&off).filter(|(_, m)| **m).map(|(p, _)| p.0[0] as f64)),
        );
        assert!(p_obj > 120.0 && p_obj > p_bg + 80.0, "pose {i}: preview object {p_obj}, background {p_bg}");
    }
}

#[test]
fn a_twin_dry_run_paused_once_and_resumed_equals_an_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, rig) = two_poses_plan(tmp.path());
    let straight = start_run(&plan, &rig, &tmp.path().join("straight"), true, RunOptions::default()).unwrap();
    assert_eq!((straight.outcome.exit, straight.simulator), (ExitStatus::Done, Some(DrySimulator::Twin)));

    // Pause in the second pose (observation 12 of the run's ~30), then resume.
    let seen = Arc::new(AtomicUsize::new(0));
    let pause = || ObserverAction::Request(ControlRequest::new(ControlAction::Pause, "test"));
    let opts = RunOptions { observer: Some(act_at(12, seen.clone(), pause)), pause: PauseBehavior::Exit, ..RunOptions::default() };
    let first = start_run(&plan, &rig, &tmp.path().join("paused"), true, opts).unwrap();
    assert_eq!(first.outcome.exit, ExitStatus::Paused, "{}", first.outcome.reason);
    assert!(first.outcome.poses_done < plan.totals.poses);
    // Resume asks for the plain simulators, but the run recorded the twin: it keeps it.
    let resumed = retry_busy(|| resume_run(&first.run, RunOptions { dry_simulator: Some(DrySimulator::Plain), ..RunOptions::default() })).unwrap();
    assert_eq!((resumed.outcome.exit, resumed.simulator), (ExitStatus::Done, Some(DrySimulator::Twin)));

    let run = RunDir::open(&first.run.path).unwrap();
    assert_eq!(comparable_records(&run).unwrap(), comparable_records(&straight.run).unwrap());
    assert_eq!(tree_hashes(&run.path.join("poses")), tree_hashes(&straight.run.path.join("poses")), "pose results bit for bit");
    assert_eq!(tree_hashes(&run.path.join("previews")), tree_hashes(&straight.run.path.join("previews")));
}
