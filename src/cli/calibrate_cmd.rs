//! `vilcap calibrate [RIG] [--steps FILE] [--non-interactive]`: the calibration wizard
//! (`vilcap::wizard`) on a rig's folder. Exits 0 when a calibration was saved, 3 when
//! the person quit (nothing saved), 1 when a step failed unattended, 2 on bad input.

use crate::cli::args::{CalibrateArgs, Global};
use crate::cli::exit;
use anyhow::{bail, Result};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use vilcap::wizard::{default_work_dir, StepsFile, Wizard, WizardConfig, WizardEnd};
use vilcap_scene::{InputError, InputErrorKind, LoadedRig};

/// A rig name under the calibration root, or a path to a rig file.
fn rig_path(rig: &str, global: &Global) -> PathBuf {
    let as_path = PathBuf::from(rig);
    if rig.ends_with(".toml") || as_path.is_file() {
        as_path
    } else {
        global.calibration_root.join(rig).join("rig.toml")
    }
}

pub fn run(args: &CalibrateArgs, global: &Global) -> Result<ExitCode> {
    let rig_path = rig_path(&args.rig, global);
    if !rig_path.is_file() {
        return Err(InputError::new(InputErrorKind::MissingFile, rig_path.display().to_string(), format!("rig `{}`: no rig file here", args.rig)).into());
    }
    let rig = LoadedRig::load(&rig_path)?;
    if rig.world.is_none() {
        bail!(
            "rig `{}` has no [world]: the wizard's steps measure on the digital twin so far; a real rig's steps through its devices are not written yet",
            rig.rig.name
        );
    }
    let steps = match &args.steps {
        Some(p) => StepsFile::load(p)?,
        None => StepsFile::default(),
    };
    let camera = match args.camera.clone().or_else(|| steps.camera.clone()) {
        Some(c) => c,
        None => rig.rig.cameras.first().map(|c| c.name.clone()).unwrap_or_default(),
    };
    if !rig.rig.cameras.iter().any(|c| c.name == camera) {
        let names: Vec<&str> = rig.rig.cameras.iter().map(|c| c.name.as_str()).collect();
        return Err(InputError::new(InputErrorKind::InvalidValue, steps.source.clone(), format!("camera `{camera}` is not in rig `{}` (it has {})", rig.rig.name, names.join(", ")))
            .field("camera")
            .into());
    }
    if !args.non_interactive && !std::io::stdin().is_terminal() {
        bail!("standard input is not a terminal: answer the wizard on one, or run it with --non-interactive (and --steps FILE)");
    }
    let cfg = WizardConfig {
        work_dir: args.work_dir.clone().unwrap_or_else(|| default_work_dir(&rig_path)),
        rig,
        rig_path,
        steps,
        camera,
        unattended: args.non_interactive,
        runner: WizardConfig::STEPS,
        threads: global.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let stdin = std::io::stdin();
    let end = Wizard::new(&cfg, stdin.lock(), std::io::stdout()).run()?;
    Ok(match end {
        WizardEnd::Saved(_) => ExitCode::from(exit::DONE),
        WizardEnd::NothingSaved { .. } => ExitCode::from(exit::STOPPED),
    })
}
