//! The illumination figures: the HDR split's bound, the compositing shader against its
//! CPU reference and against the twin's screen, a hot probe direction, the multiplexing
//! designs' var(H) on the twin and the chooser, the pose image H against the rig-ideal
//! render, the rig's coverage of its object, and the speed of composing and
//! demultiplexing.

use crate::bench::figure::{Bound, Figure, Kind};
use crate::bench::illumination_rig::{lab_composer_inputs, LabCompose};
use vilcap_illumination::levels::{split_max_error_local_steps, LevelRange, Showable};

/// The levels of a capture: 10^-2 … 10^3 (six, image-formation.md).
pub const LEVELS: (i32, i32) = (-2, 3);
/// Log-spaced values per decade in the split scan (plus every exact drive value).
pub const SPLIT_SAMPLES_PER_DECADE: usize = 20_000;
/// Poses timed for compose_ms (each composed at all six levels), frames for demux_fps.
pub const COMPOSE_TIMING_POSES: u32 = 8;
pub const DEMUX_TIMING_FRAMES: u32 = 300;

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    let range = LevelRange::new(LEVELS.0, LEVELS.1).map_err(|e| e.to_string())?;
    let lab = lab_composer_inputs(range)?;
    if accuracy {
        let showable = Showable::from_response(&lab.response).map_err(|e| e.to_string())?;
        let scan = split_max_error_local_steps(&range, &showable, SPLIT_SAMPLES_PER_DECADE);
        out.push(Figure::new("split_max_error_local_steps", scan.max_error_local_steps, "steps", Bound::AtMost(1.0), Kind::Accuracy));
        out.push(Figure::new("split_values_tried", scan.values_tried as f64, "values", Bound::Reported, Kind::Accuracy));
        out.extend(compose_figures(&lab)?);
        let orders = vilcap_multiplex::S_MATRIX_GAIN_CHECK_ORDERS;
        let gain_error = vilcap_multiplex::s_matrix_gain_error_max(&orders).map_err(|e| format!("S-matrices: {e}"))?;
        out.push(Figure::new("s_matrix_gain_error_max", gain_error, "ratio", Bound::AtMost(1e-6), Kind::Accuracy));
        out.push(Figure::new("s_matrix_orders_checked", orders.len() as f64, "orders", Bound::Reported, Kind::Accuracy));
        let window = vilcap_illumination::windows::window_solid_angle_figure(vilcap_illumination::windows::BENCH_FACE_TEXELS);
        out.push(Figure::new("window_solid_angle_rel_error", window.rel_error, "ratio", Bound::AtMost(0.005), Kind::Accuracy));
        out.extend(crate::bench::illumination_coverage::figures()?);
        out.extend(crate::bench::illumination_multiplex::figures(accuracy)?);
        out.extend(crate::bench::illumination_pose::figures()?);
    }
    if timing {
        // A frame as a capture composes it: the frames of a pose share the pose pass
        // (probe lookup, colour, the split at every level), each frame picks its levels.
        let compose = crate::bench::illumination_rig::compose_timing(&lab, COMPOSE_TIMING_POSES)?;
        out.push(Figure::new("compose_ms", compose.per_frame_ms, "ms", Bound::AtMost(30.0), Kind::Timing));
        out.push(Figure::new("compose_first_frame_of_pose_ms", compose.first_frame_of_pose_ms, "ms", Bound::Reported, Kind::Timing));
        out.push(Figure::new("compose_later_frame_ms", compose.later_frame_ms, "ms", Bound::Reported, Kind::Timing));
        out.push(Figure::new("compose_mixed_levels_frame_ms", compose.mixed_levels_frame_ms, "ms", Bound::Reported, Kind::Timing));
        let fps = crate::bench::illumination_rig::demux_fps(1024, 768, DEMUX_TIMING_FRAMES)?;
        out.push(Figure::new("demux_fps", fps, "frames/s", Bound::AtLeast(300.0), Kind::Timing));
    }
    Ok(out)
}

fn compose_figures(lab: &LabCompose) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    let steps = crate::bench::illumination_rig::compose_gpu_vs_cpu_steps(lab)?;
    out.push(Figure::new("compose_max_error_steps", steps, "steps", Bound::AtMost(1.0), Kind::Accuracy));
    let radiance = crate::bench::illumination_rig::screen_radiance_rel_error(lab)?;
    out.push(Figure::new("screen_radiance_rel_error", radiance, "ratio", Bound::AtMost(0.005), Kind::Accuracy));
    let hot = crate::bench::illumination_rig::hot_direction_error_deg(lab)?;
    out.push(Figure::new("hot_direction_error_deg", hot, "deg", Bound::AtMost(0.2), Kind::Accuracy));
    Ok(out)
}
