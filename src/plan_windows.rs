//! What a probe plan lights, for `vilcap plan` on a rig with a `[world]`: at each fixed
//! pose the screen's window as the object's reference point sees it (board frame,
//! occluders included; `windows::rasterise_window`), and over the plan the directions
//! some pose lights, and those two or more light (each such direction's light enters
//! several pose images). Solid angles in steradians of the board frame's 4π.

use std::fmt::Write;

use vilcap_illumination::windows::{rasterise_window, CubeMap, PlanRig};
use vilcap_scene::LoadedRig;

use crate::plan::{Plan, Segment};

/// Cube-map texels per face edge: about 1.4° (the coverage bench's).
const FACE_TEXELS: usize = 64;

/// One fixed pose's window.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseWindow {
    pub pose_index: usize,
    pub window_sr: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlanWindows {
    pub poses: Vec<PoseWindow>,
    /// Directions at least one pose lights.
    pub union_sr: f64,
    /// Directions two or more poses light.
    pub overlap_sr: f64,
    /// Adaptive poses, whose views are chosen at run time (not counted).
    pub adaptive_poses: usize,
}

/// The windows of `plan`'s fixed poses on `rig`'s `[world]`; `None` without one.
pub fn plan_windows(plan: &Plan, rig: &LoadedRig) -> Result<Option<PlanWindows>, String> {
    let Some(world) = rig.world.as_ref() else { return Ok(None) };
    let plan_rig = PlanRig::from_world(&rig.rig, world).map_err(|e| e.to_string())?;
    let map = CubeMap::new(FACE_TEXELS).map_err(|e| e.to_string())?;
    let mut lit_by = vec![0u32; map.texel_count()];
    let (mut poses, mut adaptive_poses) = (Vec::new(), 0);
    for segment in &plan.segments {
        match segment {
            Segment::Fixed { poses: fixed } => {
                for p in fixed {
                    let world_from_board = plan_rig.kinematics.world_from_board(p.view.pan_rad, p.view.tilt_rad);
                    let window = rasterise_window(&map, &plan_rig.scene, &world_from_board);
                    for t in window.lit.texels() {
                        lit_by[t] += 1;
                    }
                    poses.push(PoseWindow { pose_index: p.index, window_sr: window.lit.solid_angle_sr(&map) });
                }
            }
            Segment::Adaptive { count, .. } => adaptive_poses += count,
        }
    }
    // (+ 0.0: an empty sum of texels is −0.0, printed "-0.000".)
    let sr = |keep: &dyn Fn(u32) -> bool| (0..map.texel_count()).filter(|&t| keep(lit_by[t])).map(|t| map.solid_angle_sr(t)).sum::<f64>() + 0.0;
    Ok(Some(PlanWindows { poses, union_sr: sr(&|n| n >= 1), overlap_sr: sr(&|n| n >= 2), adaptive_poses }))
}

impl PlanWindows {
    /// The lines `vilcap plan` prints.
    pub fn report(&self) -> String {
        let mut out = String::new();
        // `write!` into a String cannot fail.
        let _ = writeln!(out, "probe windows (the screen as the object's reference point sees it, board frame):");
        for p in &self.poses {
            let _ = writeln!(out, "  pose {:>4}  window {:.3} sr", p.pose_index, p.window_sr);
        }
        let four_pi = 4.0 * std::f64::consts::PI;
        let _ = writeln!(out, "  lit by some pose {:.3} sr ({:.1} % of 4π), by two or more {:.3} sr", self.union_sr, 100.0 * self.union_sr / four_pi, self.overlap_sr);
        if self.adaptive_poses > 0 {
            let _ = writeln!(out, "  ({} adaptive poses are chosen at run time and not counted)", self.adaptive_poses);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{compile, CompileOptions, SequenceSource};

    /// The demo on its rig's world: every fixed pose sees a window of a screen about
    /// 0.7–0.9 sr across; together they light more than any one, never more than their
    /// sum, and what two light is within that.
    #[test]
    fn the_demo_s_windows_add_up() {
        let rig = LoadedRig::from_embedded(crate::embedded::SIM_RIG_NAME, crate::embedded::SIM_RIG, crate::embedded::SIM_CALIBRATION).unwrap();
        let seq = SequenceSource::embedded_demo();
        let plan = compile(&seq, &rig, &CompileOptions { dry_run: true, calibration_root: ".".into() }).unwrap();
        let w = plan_windows(&plan, &rig).unwrap().expect("the twin rig has a world");
        assert_eq!(w.poses.len(), 10, "{w:?}");
        assert_eq!(w.adaptive_poses, 2);
        let largest = w.poses.iter().map(|p| p.window_sr).fold(0.0, f64::max);
        let sum: f64 = w.poses.iter().map(|p| p.window_sr).sum();
        assert!(w.poses.iter().all(|p| (0.3..1.2).contains(&p.window_sr)), "{w:?}");
        assert!(w.union_sr > largest && w.union_sr <= sum + 1e-9, "{w:?}");
        assert!(w.overlap_sr >= 0.0 && w.overlap_sr <= sum - w.union_sr + 1e-9, "{w:?}");
        let text = w.report();
        assert!(text.contains("pose    0  window") && text.contains("of 4π"), "{text}");
    }
}
