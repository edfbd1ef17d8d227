//! Checks that need the object's mesh: the object in the projector's beam, a camera
//! inside the object, the mirrored sphere overlapping the object.
//!
//! "At any pan/tilt pose" is checked on a grid over the whole range the unit may reach
//! (`[pan_tilt]` limits, each minimum lowered by `backlash_approach_deg`), at most 5°
//! apart in each axis, with the object's bounding sphere grown to cover every pose
//! between grid points: turning by δ about an axis moves a point at distance ρ from it
//! by at most ρ·δ, so the radius grows by `ρ_pan·Δpan/2 + ρ_tilt·Δtilt/2` (ρ measured to
//! each axis's point, which bounds the distance to the axis). Conservative: it never
//! misses a collision; it may refuse a near miss closer than that margin.

use super::beam::{Beam, BoundingSphere};
use super::checker::{Checked, Checker};
use super::WorldSpec;
use crate::input_error::InputErrorKind as K;
use crate::rig::RigFile;
use nalgebra::{Point3, Vector3};

const MAX_STEP_DEG: f64 = 5.0;

/// Grid angles from `lo` to `hi` (degrees) at most `MAX_STEP_DEG` apart, and their step.
fn grid(lo: f64, hi: f64) -> (Vec<f64>, f64) {
    let n = ((hi - lo) / MAX_STEP_DEG).ceil().max(1.0) as usize;
    let step = (hi - lo) / n as f64;
    ((0..=n).map(|i| lo + step * i as f64).collect(), step)
}

fn v3(p: [f64; 3]) -> String {
    // A value that rounds to zero is written 0.000, not -0.000.
    let r = p.map(|v| if v.abs() < 0.0005 { 0.0 } else { v });
    format!("[{:.3}, {:.3}, {:.3}]", r[0], r[1], r[2])
}

/// The object's sphere in `W` at every grid pose, with the grown radius.
struct Sweep {
    /// (pan_deg, tilt_deg, centre in W)
    poses: Vec<(f64, f64, [f64; 3])>,
    radius_m: f64,
}

fn sweep(world: &WorldSpec, rig: &RigFile, sphere: &BoundingSphere) -> Sweep {
    let pt = &rig.pan_tilt;
    let (pans, dpan) = grid(pt.pan_min_deg - pt.backlash_approach_deg, pt.pan_max_deg);
    let (tilts, dtilt) = grid(pt.tilt_min_deg - pt.backlash_approach_deg, pt.tilt_max_deg);
    let kin = world.pan_tilt.kinematics();
    let mut poses = Vec::with_capacity(pans.len() * tilts.len());
    let mut rho_pan: f64 = 0.0;
    for &pan in &pans {
        for &tilt in &tilts {
            let c = kin.world_from_board(pan.to_radians(), tilt.to_radians()) * Point3::from(sphere.centre_m);
            rho_pan = rho_pan.max((c - Point3::from(kin.pan_axis_point_world_m)).norm());
            poses.push((pan, tilt, [c.x, c.y, c.z]));
        }
    }
    let rho_tilt = (Vector3::from(sphere.centre_m) - Vector3::from(kin.tilt_axis_point_board_m)).norm();
    let margin = rho_pan * dpan.to_radians() / 2.0 + rho_tilt * dtilt.to_radians() / 2.0;
    Sweep { poses, radius_m: sphere.radius_m + margin }
}

pub(crate) fn check_geometry(c: &Checker, world: &WorldSpec, rig: &RigFile, object: &BoundingSphere) -> Checked {
    let sweep = sweep(world, rig, object);
    beam(c, world, rig, &sweep)?;
    cameras(c, rig, &sweep)?;
    sphere(c, world, object)
}

fn beam(c: &Checker, world: &WorldSpec, rig: &RigFile, sweep: &Sweep) -> Checked {
    let p = &world.projector;
    let pose_key = if p.forward.is_some() { "forward" } else { "rotation_xyz_deg" };
    // check_values has made sure both exist.
    let (Some(pose), Some(k)) = (p.world_from_projector(), p.intrinsics(rig.projector.width_px, rig.projector.height_px)) else {
        return Err(c.err(K::MissingKey, "world.projector", pose_key, "the projector's pose or intrinsics are missing"));
    };
    let beam = Beam::new(pose, &k, rig.projector.width_px, rig.projector.height_px, &world.screen.planes());
    if beam.far_depth_m.is_nan() || beam.far_depth_m <= 0.0 {
        return Err(c.err(K::Contradiction, "world.projector", pose_key, "the screen is behind the projector: no corner of it is in front"));
    }
    if let Some(&(pan, tilt, centre)) = sweep.poses.iter().find(|(_, _, centre)| beam.may_touch(*centre, sweep.radius_m)) {
        return Err(c.err(
            K::Contradiction,
            "world.object",
            "position_m",
            format!(
                "at pan {pan:.1}°, tilt {tilt:.1}° the object's bounding sphere (centre {} m in the rig frame, radius {:.3} m) is inside the projector's beam to the screen: it would shadow the screen",
                v3(centre),
                sweep.radius_m
            ),
        ));
    }
    Ok(())
}

fn cameras(c: &Checker, rig: &RigFile, sweep: &Sweep) -> Checked {
    for (i, cam) in rig.cameras.iter().enumerate() {
        let at = Point3::from(cam.position_m);
        if let Some(&(pan, tilt, centre)) =
            sweep.poses.iter().find(|(_, _, centre)| (Point3::from(*centre) - at).norm() < sweep.radius_m)
        {
            return Err(c.err_entry(
                K::Contradiction,
                "cameras",
                i,
                "position_m",
                format!(
                    "camera `{}` at {} m is inside the object's bounding sphere (centre {} m, radius {:.3} m) at pan {pan:.1}°, tilt {tilt:.1}°",
                    cam.name,
                    v3(cam.position_m),
                    v3(centre),
                    sweep.radius_m
                ),
            ));
        }
    }
    Ok(())
}

fn sphere(c: &Checker, world: &WorldSpec, object: &BoundingSphere) -> Checked {
    let Some(s) = &world.sphere else { return Ok(()) };
    let apart = (Vector3::from(s.centre_board_m) - Vector3::from(object.centre_m)).norm();
    let needed = s.radius_m + object.radius_m;
    if apart < needed {
        return Err(c.err(
            K::Contradiction,
            "world.sphere",
            "centre_board_m",
            format!(
                "the mirrored sphere (radius {:.3} m) overlaps the object's bounding sphere (centre {} m, radius {:.3} m, board frame): centres {apart:.3} m apart, less than {needed:.3} m",
                s.radius_m,
                v3(object.centre_m),
                object.radius_m
            ),
        ));
    }
    Ok(())
}
