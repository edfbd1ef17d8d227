//! The screen's flat field `G(p)` on the twin, from the mirrored sphere's blocks.
//!
//! The sphere stays where the sphere step saw it. Its centre is measured again from its
//! outline (`bench::calibration_sphere::measure_limb`: the pose is not kept in the
//! set); the blocks are placed by the screen geometry accepted so far (the sphere
//! step's dense map, else the planar step's homography: `ScreenGeometry::screen_point_m`)
//! — each block's image is predicted from it and the sphere's centre, and found there.
//! With no screen geometry in the set yet the step measures the sphere's rays itself
//! (`measure_sphere`, onto the rig file's plane) and says so. Then
//! `measure_screen_flat`: rows of white blocks over the on-screen projector, each row's
//! blocks sized so that their images are at least 11 camera px across, lit in four
//! phases; each block read by the mean of its image's core, divided by chrome's Fresnel
//! reflectance at its incidence, and `log G` fitted as a cubic, mean 1 over the blocks'
//! extent (`vilcap_calibrate::fit_screen_flat_field`). Outside that extent `G` holds
//! the extent's edge values (a note says where).
//!
//! Judged without the truth: the share of the blocks shown that the map used (found
//! where the geometry put them, a core of ≥ 3 × 3 px, within the rim rule, not an
//! outlier), the blocks' RMS about the smooth map (the screen's texture at a block's
//! scale and the noise; the twin: ≈ 0.2 %), how far the images fell from where the
//! accepted geometry and the re-measured centre put them (the twin: ≈ 0.15 px; a moved
//! sphere or a wrong map shows here first), the outline fit's RMS, and `G`'s range (a
//! map that is 0 somewhere or spans more than 16 : 1 is not a screen's fall-off).

use super::step::{StepContext, StepId, StepOutcome};
use crate::bench::calibration_sphere::{measure_limb, measure_screen_flat, measure_sphere, sphere_rig, FLAT_EXPOSURES, SPHERE_RADIUS_M};
use crate::bench::figure::{Bound, Figure, Kind};
use crate::wizard::steps_rig::SPHERE_LIMB_RMS_MAX_PX;
use crate::wizard::Preview;
use nalgebra::Point3;
use std::collections::BTreeMap;
use vilcap_calibrate::{FlatBlockOutcome, SphereMaterial, MIN_CORE_PIXELS};
use vilcap_scene::calibration::CalibrationSet;

/// Share of the blocks shown that the map uses (the twin: all of them; the blocks are
/// sized for their images to hold a core, so a shortfall is blocks not found or spoilt).
pub const SCREEN_FLAT_BLOCKS_USED_MIN: f64 = 0.8;
/// The used blocks' RMS about the smooth map (the twin: ≈ 0.002).
pub const SCREEN_FLAT_FIT_RMS_MAX_REL: f64 = 0.01;
/// The images' RMS distance from their predicted place (the twin: ≈ 0.15 px after the
/// sphere step, ≈ 0.3 px from the planar homography alone).
pub const SCREEN_FLAT_PREDICTION_RMS_MAX_PX: f64 = 1.0;
/// `G`'s least and largest value over the map (mean 1; the twin: ≈ 0.62 and 1.47).
pub const SCREEN_FLAT_GAIN_MIN_REL: f64 = 0.25;
pub const SCREEN_FLAT_GAIN_MAX_REL: f64 = 4.0;

fn check(name: &str, value: f64, unit: &str, bound: Bound) -> Figure {
    Figure::new(name, value, unit, bound, Kind::Accuracy)
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

pub fn screen_flat_field(ctx: &StepContext) -> Result<StepOutcome, String> {
    let step = StepId::ScreenFlatField;
    let err = |e: String| format!("{}: {e}", step.name());
    if let Some(k) = ctx.params.keys().next() {
        return Err(err(format!("`{k}`: the step takes no parameters")));
    }
    let world = ctx.rig.world.as_ref().ok_or_else(|| err(format!("rig {} has no [world]: the twin has nothing to render (a real rig's step needs its devices)", ctx.rig.rig.name)))?;
    let rig_world = crate::twin_world::rig_world(&ctx.rig.rig, world, 1).map_err(|e| err(e.to_string()))?;
    let o_board = Point3::from(rig_world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m));
    let o = world.world_from_board(0.0, 0.0) * o_board;
    let camera = ctx.rig.rig.cameras.iter().find(|c| c.name == ctx.camera).ok_or_else(|| err(format!("the rig has no camera `{}`", ctx.camera)))?;
    let panels: Vec<_> = rig_world.screen.panels.iter().map(|p| p.world_from_panel).collect();
    let s = sphere_rig(rig_world, o, SPHERE_RADIUS_M, camera.position_m).map_err(err)?;
    let rig_px = [ctx.rig.rig.projector.width_px, ctx.rig.rig.projector.height_px];
    if s.projector_px() != rig_px {
        return Err(err(format!("the twin's projector is {:?} px, the rig's {rig_px:?}", s.projector_px())));
    }
    let seed = ctx.step_seed(step);
    let mut notes = Vec::new();
    let mut inputs = Vec::new();
    // The blocks are placed by the accepted screen geometry; the sphere's centre from
    // its outline, measured again.
    let (geometry, limb_fit, source) = match &ctx.so_far.screen {
        Some(g) if [g.projector_width_px, g.projector_height_px] == rig_px => {
            let (_, limb_fit) = measure_limb(&s, SPHERE_RADIUS_M, seed, ctx.threads).map_err(err)?;
            let source = if g.dense_map.is_some() { "the sphere step's dense map" } else { "the planar-screen step's homography (no sphere map in the set)" };
            (g.clone(), limb_fit, source)
        }
        Some(g) => return Err(err(format!("the set's screen geometry is for a {} × {} projector, the rig's is {} × {}", g.projector_width_px, g.projector_height_px, rig_px[0], rig_px[1]))),
        None => {
            let [plane] = panels.as_slice() else { return Err(err(format!("no screen geometry in the set, and the rig file's screen has {} planes: run the planar-screen and sphere steps first", panels.len()))) };
            notes.push("no screen geometry in the set yet: the sphere's rays were measured here onto the rig file's [world.screen] plane to place the blocks; run the sphere step first for its map".into());
            let m = measure_sphere(&s, plane, SPHERE_RADIUS_M, seed, ctx.threads).map_err(err)?;
            inputs.push(format!("screen-flat-field: {} block frames of the sphere's ray grid to place the blocks (no sphere step accepted)", m.frames));
            (m.fit.geometry, m.limb_fit, "the rays measured in this step")
        }
    };
    let material = SphereMaterial::CHROME_GREEN;
    let m = measure_screen_flat(&s, &geometry, limb_fit.centre_world_m, SPHERE_RADIUS_M, material, seed, ctx.threads).map_err(err)?;
    let fit = &m.fit;
    let (shown, found) = (m.cells.len(), m.blocks.len());
    let limb_rms_px = limb_fit.residual_rms_rad * s.camera_focal_px();
    let [gain_min, gain_max] = fit.gain_range;
    let cores = fit.blocks.iter().filter(|b| b.outcome == FlatBlockOutcome::Used).map(|b| b.core_pixels).min().unwrap_or(0);
    let checks = vec![
        check("screen_flat_blocks_used_share", fit.blocks_used as f64 / shown.max(1) as f64, "ratio", Bound::AtLeast(SCREEN_FLAT_BLOCKS_USED_MIN)),
        check("screen_flat_fit_residual_rms_rel", fit.residual_rms_rel, "ratio", Bound::AtMost(SCREEN_FLAT_FIT_RMS_MAX_REL)),
        check("screen_flat_prediction_rms_px", m.prediction_rms_px, "px", Bound::AtMost(SCREEN_FLAT_PREDICTION_RMS_MAX_PX)),
        check("screen_flat_limb_rms_px", limb_rms_px, "px", Bound::AtMost(SPHERE_LIMB_RMS_MAX_PX)),
        check("screen_flat_gain_min_rel", gain_min, "ratio", Bound::AtLeast(SCREEN_FLAT_GAIN_MIN_REL)),
        check("screen_flat_gain_max_rel", gain_max, "ratio", Bound::AtMost(SCREEN_FLAT_GAIN_MAX_REL)),
        check("screen_flat_block_median_px", f64::from(m.median_block_px), "px", Bound::Reported),
        check("screen_flat_blocks_shown", shown as f64, "blocks", Bound::Reported),
        check("screen_flat_blocks_found", found as f64, "blocks", Bound::Reported),
        check("screen_flat_blocks_too_small", fit.blocks_too_small as f64, "blocks", Bound::Reported),
        check("screen_flat_blocks_masked", fit.blocks_masked as f64, "blocks", Bound::Reported),
        check("screen_flat_blocks_dropped", fit.blocks_dropped as f64, "blocks", Bound::Reported),
        check("screen_flat_core_pixels_min", cores as f64, "px", Bound::Reported),
        check("screen_flat_fresnel_min", fit.fresnel_range[0], "ratio", Bound::Reported),
        check("screen_flat_fresnel_max", fit.fresnel_range[1], "ratio", Bound::Reported),
    ];
    let residuals = BTreeMap::from([
        ("screen_flat_fit_residual_rms_rel".to_string(), fit.residual_rms_rel),
        ("screen_flat_prediction_rms_px".to_string(), m.prediction_rms_px),
        ("screen_flat_gain_min_rel".to_string(), gain_min),
        ("screen_flat_gain_max_rel".to_string(), gain_max),
        ("screen_flat_limb_rms_rad".to_string(), limb_fit.residual_rms_rad),
    ]);
    if found < shown {
        notes.push(format!("{} of {shown} not found where the screen geometry puts their image", plural(shown - found, "block", "blocks")));
    }
    for (what, outcome, n) in [
        (format!("with a core under {MIN_CORE_PIXELS} px (3 × 3: their image too small)"), FlatBlockOutcome::TooSmall, fit.blocks_too_small),
        ("beyond the rim rule (75° incidence)".to_string(), FlatBlockOutcome::Masked, fit.blocks_masked),
        ("missed the sphere".to_string(), FlatBlockOutcome::Missed, fit.blocks_missed),
        ("off the smooth map: dropped as outliers".to_string(), FlatBlockOutcome::Outlier, fit.blocks_dropped),
    ] {
        if n > 0 {
            let at: Vec<String> = fit.blocks.iter().filter(|b| b.outcome == outcome).map(|b| format!("({:.0}, {:.0})", b.projector_px[0], b.projector_px[1])).collect();
            notes.push(format!("{} {what}: projector px {}", plural(n, "block", "blocks"), at.join(", ")));
        }
    }
    let [x0, y0, x1, y1] = fit.extent_px;
    notes.push(format!("G is fitted over projector px [{x0}, {x1}] × [{y0}, {y1}]; outside it each pixel holds the nearest edge value (nothing measured there)"));
    inputs.push(format!(
        "screen-flat-field: 1 limb image, {} frames × {FLAT_EXPOSURES} exposures of {shown} blocks ({}–{} px, median {}; {found} found, {} used), sphere radius {} mm, chrome (n {}, k {}); blocks placed by {source}",
        m.frames,
        m.cells.iter().map(|c| c.block_px).min().unwrap_or(0),
        m.cells.iter().map(|c| c.block_px).max().unwrap_or(0),
        m.median_block_px,
        fit.blocks_used,
        SPHERE_RADIUS_M * 1e3,
        material.eta,
        material.kappa
    ));
    let frame = &m.first_frame;
    let preview = Some(Preview::scaled_to_peak(
        frame.width_px,
        frame.height_px,
        &frame.pixels,
        format!("the first of {} phases of white blocks in the sphere ({} × {} px around the screen's reflection)", m.frames, frame.width_px, frame.height_px),
    ));
    let table = m.fit.flat_field.clone();
    let apply = Box::new(move |set: &mut CalibrationSet| set.screen_flat_field = Some(table.clone()));
    Ok(StepOutcome { checks, residuals, inputs, notes, preview, apply })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wizard::step::StepContext;
    use crate::wizard::test_support::{accept, empty_set, twin};
    use vilcap_scene::LoadedRig;
    use vilcap_twin::rig::{PreparedRig, TruthOptions};

    fn ctx<'a>(rig: &'a LoadedRig, attempt: u32, params: &'a toml::Table, so_far: &'a CalibrationSet) -> StepContext<'a> {
        crate::wizard::test_support::ctx(rig, attempt, 11, params, so_far)
    }

    /// Projector colour on few drives (its own test runs the full sweep).
    fn colour_params() -> toml::Table {
        toml::from_str("frames_per_patch = 1\nblack_frames = 4\nramp_stride = 8").unwrap()
    }

    /// The twin's screen planes as the accepted screen geometry (a stand-in for the
    /// planar-screen step, whose own test runs it): the step places its blocks by them,
    /// fills `screen_flat_field` at the projector's size, passes its checks, and the
    /// projector-colour step run after it divides by it and passes too. A misspelt
    /// parameter is refused.
    #[test]
    fn screen_flat_field_fills_the_set_and_projector_colour_passes_after_it() {
        let rig = twin();
        let world = rig.world.as_ref().unwrap();
        let truth = PreparedRig::new(crate::twin_world::rig_world(&rig.rig, world, 1).unwrap()).unwrap().true_calibration(&TruthOptions::default()).unwrap();
        let mut set = empty_set();
        set.screen = truth.screen.clone();
        let none = toml::Table::new();
        let started = std::time::Instant::now();
        let out = screen_flat_field(&ctx(&rig, 0, &none, &set.clone())).unwrap();
        let secs = started.elapsed().as_secs_f64();
        accept(&out, &mut set);
        let flat = set.screen_flat_field.clone().expect("the screen flat field");
        assert_eq!((flat.map.width_px, flat.map.height_px), (rig.rig.projector.width_px, rig.rig.projector.height_px));
        assert!(out.inputs.iter().any(|i| i.contains("homography")), "{:?}", out.inputs);
        let preview = out.preview.as_ref().unwrap();
        assert!(preview.grey.len() == (preview.width_px * preview.height_px) as usize && preview.grey.iter().all(|g| (0.0..=1.0).contains(g)));
        assert!(preview.grey.iter().any(|g| *g > 0.9));
        eprintln!("screen-flat-field: {secs:.1} s; {:?}", out.checks.iter().map(|f| f.to_string()).collect::<Vec<_>>());
        // The test (not the step) may look at the truth: the map is the twin's G at the
        // blocks' scale within the bench's bound over the whole lit screen (the edges,
        // where the map holds its extent's edge values, included).
        let side = out.checks.iter().find(|f| f.name == "screen_flat_block_median_px").unwrap().value as u32;
        let (w, h) = (flat.map.width_px, flat.map.height_px);
        let judged = crate::bench::calibration_sphere::judge_flat(truth.screen_flat_field.as_ref().unwrap(), &flat, [0, 0, w - 1, h - 1], side).unwrap();
        eprintln!("against the truth at the blocks' scale: {:.4} over {:.3} of the lit screen ({:.4} pixel by pixel)", judged.rel_error, judged.judged_share, judged.rel_error_pixel);
        assert!(judged.rel_error < 0.01 && judged.judged_share > 0.99, "{} over {}", judged.rel_error, judged.judged_share);

        let params = colour_params();
        let colour = crate::wizard::steps_camera::projector_colour(&ctx(&rig, 0, &params, &set.clone())).unwrap();
        assert!(!colour.notes.iter().any(|n| n.contains("no screen flat field")), "{:?}", colour.notes);
        accept(&colour, &mut set);
        assert!(set.camera("cam0").unwrap().black_level.as_ref().unwrap().map.is_some());

        let typo: toml::Table = toml::from_str("blocks = 4").unwrap();
        assert!(screen_flat_field(&ctx(&rig, 0, &typo, &set)).err().unwrap().contains("`blocks`"));
    }

    /// The wizard's order on the twin with defaults: sphere, screen flat field (placed by
    /// the sphere's dense map), projector colour; timed (`-- --ignored --nocapture`).
    #[test]
    #[ignore]
    fn sphere_then_screen_flat_then_colour_timed() {
        let rig = twin();
        let none = toml::Table::new();
        let mut set = empty_set();
        let started = std::time::Instant::now();
        let sphere = crate::wizard::steps_rig::sphere(&ctx(&rig, 0, &none, &set.clone())).unwrap();
        eprintln!("sphere: {:.1} s", started.elapsed().as_secs_f64());
        accept(&sphere, &mut set);
        for attempt in [0, 1] {
            let started = std::time::Instant::now();
            let out = screen_flat_field(&ctx(&rig, attempt, &none, &set.clone())).unwrap();
            eprintln!("screen-flat-field (attempt {attempt}): {:.1} s", started.elapsed().as_secs_f64());
            for f in &out.checks {
                eprintln!("  {f}");
            }
            for n in &out.notes {
                eprintln!("  note: {n}");
            }
            assert!(out.inputs.iter().any(|i| i.contains("dense map")), "{:?}", out.inputs);
            let mut again = set.clone();
            accept(&out, &mut again);
            if attempt == 1 {
                assert_ne!(again.screen_flat_field, set.screen_flat_field);
            }
            set = again;
        }
        let started = std::time::Instant::now();
        let colour = crate::wizard::steps_camera::projector_colour(&ctx(&rig, 0, &none, &set.clone())).unwrap();
        eprintln!("projector-colour: {:.1} s", started.elapsed().as_secs_f64());
        accept(&colour, &mut set);
    }
}
