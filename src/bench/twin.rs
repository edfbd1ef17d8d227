//! The digital twin's figures: the sensor's noise model on raw photosites; the
//! ground-truth renderer's furnace test, the materials' directional albedo, the probe
//! convention seen in a mirrored sphere, the Reference mode's own integration error and
//! the Preview mode's error and speed; the near-field rig renderer's checks, a corner
//! screen's wall-to-wall light (path depth 2), the room's light and the board's bounce among them.

use crate::bench::figure::{Bound, Figure, Kind};
use vilcap_twin::ground_truth as gt;
use vilcap_twin::rig::{checks as rig_checks, RigRenderOptions};

/// Photosites per signal level (the issue asks for at least 10⁵).
pub const NOISE_SAMPLES_PER_LEVEL: usize = 100_000;
/// Furnace image size: enough object pixels to see the worst texel.
pub const FURNACE_SIZE_PX: u32 = 48;
/// The Preview figure's image (the issue: "a ground-truth view").
pub const PREVIEW_TIMING_SIZE_PX: u32 = 512;
/// Preview against Reference: the Reference render dominates, so a smaller image.
pub const PREVIEW_ACCURACY_SIZE_PX: u32 = 128;
/// The Reference mode's integration error: Reference at the default light grid against
/// one twice as fine, pixel centres.
pub const REFERENCE_ERROR_SIZE_PX: u32 = 48;
/// frame_ms: the camera frame, averaged over this many frames of one pose
/// (a pose of six levels over a handful of regions, with its black frames).
pub const FRAME_TIMING_FRAMES: u32 = 32;

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if accuracy {
        let noise = vilcap_twin::sensor::noise_variance_check(NOISE_SAMPLES_PER_LEVEL, 2024);
        if let Some(why) = &noise.failure {
            return Err(format!("noise check could not run: {why}"));
        }
        out.push(Figure::new("noise_variance_rel_error", noise.max_rel_error, "ratio", Bound::AtMost(0.03), Kind::Accuracy));
        let furnace = vilcap_twin::ground_truth::furnace_check(FURNACE_SIZE_PX).map_err(|e| e.to_string())?;
        out.push(Figure::new("furnace_rel_error", furnace.max_rel_error, "ratio", Bound::AtMost(0.003), Kind::Accuracy));
        let (max_albedo, quadrature_error) = vilcap_twin::ground_truth::max_albedo_check();
        out.push(Figure::new("max_albedo", max_albedo, "ratio", Bound::AtMost(1.0 + 1e-3), Kind::Accuracy));
        out.push(Figure::new("max_albedo_quadrature_error", quadrature_error, "ratio", Bound::Reported, Kind::Accuracy));
        let convention = gt::probe_convention_offset_px().map_err(|e| e.to_string())?;
        out.push(Figure::new("probe_convention_offset_px", convention.offset_px, "px", Bound::AtMost(0.5), Kind::Accuracy));
        let reference = gt::ground_truth_reference_mc_rel_error(REFERENCE_ERROR_SIZE_PX, gt::DEFAULT_LIGHT_ROWS, 1).map_err(|e| e.to_string())?;
        out.push(Figure::new("ground_truth_reference_mc_rel_error", reference.rel_error, "ratio", Bound::AtMost(0.002), Kind::Accuracy));
        let preview = gt::ground_truth_preview_rel_error(PREVIEW_ACCURACY_SIZE_PX).map_err(|e| e.to_string())?;
        out.push(Figure::new("ground_truth_preview_rel_error", preview.rel_error, "ratio", Bound::AtMost(0.01), Kind::Accuracy));

        // The near-field rig renderer.
        let ff = rig_checks::form_factor_check().map_err(|e| e.to_string())?;
        out.push(Figure::new("form_factor_rel_error", ff.form_factor_rel_error, "ratio", Bound::AtMost(0.003), Kind::Accuracy));
        let mirror = rig_checks::mirror_reflection_check().map_err(|e| e.to_string())?;
        out.push(Figure::new("mirror_reflection_error_px", mirror.mirror_reflection_error_px, "px", Bound::AtMost(0.1), Kind::Accuracy));
        out.push(Figure::new("mirror_flux_rel_error", mirror.mirror_flux_rel_error, "ratio", Bound::AtMost(0.01), Kind::Accuracy));
        out.push(Figure::new("mirror_spot_size_px", mirror.spot_size_px, "px", Bound::AtMost(0.1), Kind::Accuracy));
        let reference = rig_checks::render_vs_reference_check(&RigRenderOptions::default()).map_err(|e| e.to_string())?;
        out.push(Figure::new("render_rel_error_vs_reference", reference.render_rel_error_vs_reference, "ratio", Bound::AtMost(0.005), Kind::Accuracy));
        out.push(Figure::new("render_error_vs_reference_sigma", reference.render_error_vs_reference_sigma, "sigma", Bound::AtMost(0.3), Kind::Accuracy));
        // Path depth 2 on a corner screen: one wall lit by the other, against the exact
        // sum over the other wall's pixel quads.
        let walls = rig_checks::interwall_check().map_err(|e| e.to_string())?;
        out.push(Figure::new("interwall_rel_error", walls.interwall_rel_error, "ratio", Bound::AtMost(rig_checks::INTERWALL_BOUND_REL), Kind::Accuracy));
        out.push(Figure::new("interwall_near_fold_rel_error", walls.near_fold_rel_error, "ratio", Bound::Reported, Kind::Accuracy));
        out.push(Figure::new("interwall_second_order_share", walls.second_order_share, "ratio", Bound::Reported, Kind::Accuracy));
        // The room (path depth 3): a plate's light off a black-draped lab's walls against
        // the integrating sphere's closed form.
        let room = rig_checks::room_check(&RigRenderOptions::default()).map_err(|e| e.to_string())?;
        out.push(Figure::new("room_rel_error", room.room_rel_error, "ratio", Bound::AtMost(rig_checks::ROOM_BOUND_REL), Kind::Accuracy));
        out.push(Figure::new("room_share", room.room_share, "ratio", Bound::Reported, Kind::Accuracy));
        // The board's bounce (path depth 2): the default object resting on a white
        // board, at the renderer's board grid against one four times finer.
        let board = rig_checks::board_bounce_check(&RigRenderOptions::default()).map_err(|e| e.to_string())?;
        out.push(Figure::new("board_bounce_rel_error", board.board_bounce_rel_error, "ratio", Bound::AtMost(rig_checks::BOARD_BOUNCE_BOUND_REL), Kind::Accuracy));
        out.push(Figure::new("board_bounce_share", board.board_bounce_share, "ratio", Bound::Reported, Kind::Accuracy));
    }
    if timing {
        let preview = gt::ground_truth_preview_secs(PREVIEW_TIMING_SIZE_PX).map_err(|e| e.to_string())?;
        out.push(Figure::new("ground_truth_preview_secs", preview.preview_secs, "s", Bound::AtMost(1.0), Kind::Timing));
        out.push(Figure::new("ground_truth_preview_first_view_secs", preview.first_view_secs, "s", Bound::Reported, Kind::Timing));
        let timing = rig_checks::frame_timing(1024, 768, FRAME_TIMING_FRAMES, &RigRenderOptions::default()).map_err(|e| e.to_string())?;
        out.push(Figure::new("frame_ms", timing.frame_ms, "ms", Bound::AtMost(100.0), Kind::Timing));
        out.push(Figure::new("frame_pose_setup_ms", timing.pose_setup_ms, "ms", Bound::Reported, Kind::Timing));
        out.push(Figure::new("frame_per_frame_ms", timing.per_frame_render_ms, "ms", Bound::Reported, Kind::Timing));
        out.push(Figure::new("frame_triangles", timing.triangles as f64, "triangles", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}
