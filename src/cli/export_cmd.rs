//! `vilcap export-scene [SEQUENCE] --out DIR [--probe FILE.exr] [--blender-probe]`:
//! the twin's scene as an independent renderer can rebuild it (docs/scene-export.md):
//! the object, its material, the probe and its convention, the cameras, the screen,
//! the light paths, and the board's pose for every view the sequence plans (fixed
//! segments, and every candidate of an adaptive one, since its choice is made at run
//! time).

use crate::cli::args::{ExportArgs, Global};
use anyhow::{anyhow, Context, Result};
use std::process::ExitCode;
use vilcap::plan::{compile, resolve_rig, CompileOptions, Segment, SequenceSource};
use vilcap_scene::export::{export_scene, SceneInput};
use vilcap_scene::probe::{read_probe_exr, EnvRotation};

/// Rows of the built-in probe when none is given (the ground-truth figures' sky and sun).
const BUILT_IN_PROBE_ROWS: usize = 256;

pub fn run(args: &ExportArgs, global: &Global) -> Result<ExitCode> {
    let seq = match &args.sequence {
        Some(path) => SequenceSource::load(path)?,
        None => SequenceSource::embedded_demo(),
    };
    let opts = CompileOptions { dry_run: true, calibration_root: global.calibration_root.clone() };
    let rig = resolve_rig(&seq, &opts)?;
    let plan = compile(&seq, &rig, &opts)?;
    let world = rig
        .world
        .as_ref()
        .ok_or_else(|| anyhow!("{}: [world]: missing: the rig has no physical description to export [missing-key]", rig.source))?;
    let probe = match &args.probe {
        Some(path) => {
            let p = read_probe_exr(path).with_context(|| format!("probe {}", path.display()))?;
            if args.blender_probe {
                p.flipped_u()
            } else {
                p
            }
        }
        None => vilcap_twin::ground_truth::preview_scene_probe(BUILT_IN_PROBE_ROWS).map_err(|e| anyhow!("built-in probe: {e}"))?,
    };
    let mut views = Vec::new();
    for segment in &plan.segments {
        match segment {
            Segment::Fixed { poses } => views.extend(poses.iter().map(|p| p.view)),
            Segment::Adaptive { candidates, .. } => views.extend(candidates.iter().copied()),
        }
    }
    let world_from_board: Vec<_> = views.iter().map(|v| world.world_from_board(v.pan_rad, v.tilt_rad)).collect();
    let env = EnvRotation::spin(0.0).map_err(|e| anyhow!("{e}"))?;
    let input = SceneInput { world, rig: &rig.rig, probe: &probe, env, world_from_board: &world_from_board, screen_frames: &[] };
    export_scene(&args.out, &input).with_context(|| format!("exporting to {}", args.out.display()))?;
    println!("exported {} poses of {} to {}", world_from_board.len(), rig.source, args.out.join("scene.json").display());
    Ok(ExitCode::SUCCESS)
}
