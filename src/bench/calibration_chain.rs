//! The screen's calibrations as the wizard chains them, on the default twin rig: the
//! planar-screen step (its plane), then the sphere step with the reflected rays met with
//! that measured plane — no true value enters — judged against the twin's true screen
//! points: `sphere_ray_rms_deg_chained`, the rays from the object's centre to the
//! sphere's dense map against the truth, over the lit projector pixels the map covers.
//! The sphere bench's `sphere_ray_rms_deg` stands in for the plane with the truth moved
//! by the planar bound; this is the same figure with the plane the planar step measured.

use crate::bench::calibration_sphere::{ray_rms_rad_of, sphere_rig, SPHERE_RADIUS_M};
use crate::bench::figure::{Bound, Figure, Kind};
use crate::wizard::{run_step, StepContext, StepId};
use nalgebra::Point3;
use vilcap_scene::calibration::{CalibrationSet, CalibrationSource, Provenance};
use vilcap_scene::LoadedRig;
use vilcap_twin::rig::TruthOptions;

const SEED: u64 = 5022;

pub fn chained_sphere_ray_rms_rad() -> Result<(f64, usize), String> {
    let rig = LoadedRig::from_embedded(crate::bench::drivers_code::TWIN_RIG_NAME, crate::bench::drivers_code::TWIN_RIG, crate::bench::drivers_code::TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    let provenance = Provenance { created_utc: "2026-01-01T00:00:00Z".into(), software_version: "bench".into(), source: CalibrationSource::Measured, inputs: vec![], residuals: Default::default() };
    let mut set = CalibrationSet::new(&rig.rig.name, provenance);
    let camera = rig.rig.cameras.first().ok_or("the twin rig has no camera")?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let params = toml::Table::new();
    for step in [StepId::PlanarScreen, StepId::Sphere] {
        let ctx = StepContext { rig: &rig, camera: &camera.name, attempt: 0, seed: SEED, params: &params, so_far: &set, threads };
        let outcome = run_step(step, &ctx)?;
        if !outcome.passes() {
            return Err(format!("{}: its checks fail on the twin", step.name()));
        }
        (outcome.apply)(&mut set);
    }
    let estimate = set.screen.as_ref().ok_or("no screen after the sphere step")?;
    let map = estimate.dense_map.as_ref().ok_or("the sphere step left no dense map")?;
    // The twin as the sphere step sets it up, for its truth and its lit pixels.
    let world = rig.world.as_ref().ok_or("the twin rig has no [world]")?;
    let rig_world = crate::twin_world::rig_world(&rig.rig, world, 1).map_err(|e| e.to_string())?;
    let o_board = Point3::from(rig_world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m));
    let o = world.world_from_board(0.0, 0.0) * o_board;
    let s = sphere_rig(rig_world, o, SPHERE_RADIUS_M, camera.position_m)?;
    let truth = s.rig.true_calibration(&TruthOptions { counts_per_sec_per_radiance_rel: 1.0, ..Default::default() }).map_err(|e| e.to_string())?;
    let truth = truth.screen.ok_or("the twin's truth has no screen")?;
    // Judged where the map holds points.
    let (w, h) = (map.width_px, map.height_px);
    let x = map.image.channels.first().map(|(_, v)| v).ok_or("the dense map has no channels")?;
    let defined: Vec<(u32, u32)> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|(px, py)| x[(py * w + px) as usize].is_finite()).collect();
    let extent = defined.iter().fold([u32::MAX, u32::MAX, 0, 0], |e, (px, py)| [e[0].min(*px), e[1].min(*py), e[2].max(*px), e[3].max(*py)]);
    if defined.is_empty() {
        return Err("the dense map holds no point".into());
    }
    ray_rms_rad_of(&s, &truth, estimate, extent)
}

pub fn figures(accuracy: bool, _timing: bool) -> Result<Vec<Figure>, String> {
    if !accuracy {
        return Ok(vec![]);
    }
    let (rms_rad, pixels) = chained_sphere_ray_rms_rad()?;
    Ok(vec![
        Figure::new("sphere_ray_rms_deg_chained", rms_rad.to_degrees(), "deg", Bound::AtMost(0.3), Kind::Accuracy),
        Figure::new("sphere_ray_chained_judged_pixels", pixels as f64, "px", Bound::Reported, Kind::Accuracy),
    ])
}
