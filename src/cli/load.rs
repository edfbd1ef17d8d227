//! Sequence → checked plan, shared by `plan`, `dry-run` and `capture`: everything is
//! validated (disk space included) before the first motion.

use crate::cli::args::Global;
use anyhow::Result;
use std::path::Path;
use vilcap::plan::{check_disk, compile, free_bytes, resolve_rig, CompileOptions, Plan, SequenceSource};
use vilcap_scene::{InputError, InputErrorKind, LoadedRig};

pub fn load_plan(sequence: Option<&Path>, global: &Global, dry_run: bool) -> Result<(Plan, LoadedRig)> {
    let seq = match sequence {
        Some(path) => SequenceSource::load(path)?,
        None => SequenceSource::embedded_demo(),
    };
    let opts = CompileOptions { dry_run, calibration_root: global.calibration_root.clone() };
    let rig = resolve_rig(&seq, &opts)?;
    check_calibration_content(&rig)?;
    let plan = compile(&seq, &rig, &opts)?;
    if !dry_run && plan.probe.is_some() {
        check_compose_calibration(&rig, &plan)?;
    }
    let free = free_space(&global.runs_root).map_err(|e| {
        InputError::new(InputErrorKind::Io, global.runs_root.display().to_string(), format!("cannot read free space: {e}"))
    })?;
    check_disk(&plan, &global.runs_root, free)?;
    Ok((plan, rig))
}

/// The hash says the calibration is the one the rig names; this says it is one the rig
/// can use: it loads (sidecars and their hashes), validates, and fits the rig (its name,
/// cameras, image sizes, the projector's resolution).
pub fn check_calibration_content(rig: &LoadedRig) -> Result<()> {
    use vilcap_scene::calibration::CalibrationError;
    match rig.load_calibration() {
        Ok(_) => Ok(()),
        // As an input error, so it exits as bad input.
        Err(CalibrationError::Input(e)) => Err(e.into()),
        Err(e) => Err(e.into()),
    }
}

/// A capture with a probe composes its frames from the rig's calibration
/// (`probe_frames::compose_tables`): a table it lacks is bad input, named with
/// the file before a run folder exists.
fn check_compose_calibration(rig: &LoadedRig, plan: &Plan) -> Result<()> {
    use vilcap_scene::calibration::CalibrationError;
    let Some(set) = rig.load_calibration()? else {
        return Err(InputError::new(InputErrorKind::Contradiction, rig.source.clone(), "the plan shows a light probe, and an embedded rig has no calibration file to compose it from").field("calibration_file").into());
    };
    let camera = plan.template.cameras.first().map(String::as_str).unwrap_or_default();
    match vilcap::probe_frames::compose_tables(&set, camera) {
        Ok(_) => Ok(()),
        Err(CalibrationError::MissingTable { file, table, hint }) => {
            Err(InputError::new(InputErrorKind::Contradiction, file, format!("the plan shows a light probe, composed from this calibration, which has no usable `{table}` table: {hint}")).field(table).into())
        }
        Err(e) => Err(e.into()),
    }
}

/// A dry run on the twin renders the rig's `[world]`: a world the renderer cannot
/// render (a light path it does not model) is bad input, refused before a run folder
/// exists — not a failed run.
pub fn check_twin_world(rig: &LoadedRig) -> Result<()> {
    let Some(world) = rig.world.as_ref() else { return Ok(()) };
    let decimation = vilcap::twin_world::TwinRenderOptions::dry_run().projector_decimation;
    use vilcap::twin_world::TwinWorldError;
    match vilcap::twin_world::rig_world(&rig.rig, world, decimation) {
        Ok(_) => Ok(()),
        Err(TwinWorldError::NotModelled { field, reason, .. } | TwinWorldError::Invalid { field, reason, .. }) => {
            // `field` is dotted from [world]: the last part is the key, the rest its table.
            let (table, key) = field.rsplit_once('.').unwrap_or(("world", field.as_str()));
            let location = vilcap_scene::input_error::find_key(&rig.text, table, key, 0);
            Err(InputError::new(InputErrorKind::Contradiction, rig.source.clone(), format!("{reason} (or dry-run with --plain-sim)"))
                .at(location)
                .field(field.clone())
                .into())
        }
        Err(e) => Err(InputError::new(InputErrorKind::InvalidValue, rig.source.clone(), format!("{e} (or dry-run with --plain-sim)")).into()),
    }
}

/// Free bytes where runs go. Tests may inject it (`VILCAP_FREE_BYTES`, test builds only).
fn free_space(runs_root: &Path) -> std::io::Result<u64> {
    #[cfg(feature = "test-hooks")]
    if let Ok(v) = std::env::var("VILCAP_FREE_BYTES") {
        return v.parse().map_err(|e| std::io::Error::other(format!("VILCAP_FREE_BYTES={v}: {e}")));
    }
    free_bytes(runs_root)
}
