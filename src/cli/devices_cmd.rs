//! `vilcap devices`: what a rig file names, and whether each device answers.

use crate::cli::args::{DevicesArgs, Global};
use anyhow::Result;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;
use vilcap::embedded::{SIM_CALIBRATION, SIM_RIG, SIM_RIG_NAME};
use vilcap_api::{Clock, Lifecycle, PanTiltPosition, Unconfigured, WallClock, WireLog};
use vilcap_scene::rig::CameraDriver;
use vilcap_scene::LoadedRig;

fn load(args: &DevicesArgs, global: &Global) -> Result<LoadedRig> {
    Ok(match &args.rig {
        None => LoadedRig::from_embedded(SIM_RIG_NAME, SIM_RIG, SIM_CALIBRATION)?,
        Some(r) if r.ends_with(".toml") || r.contains('/') => LoadedRig::load(Path::new(r))?,
        Some(name) => LoadedRig::load(&global.calibration_root.join(name).join("rig.toml"))?,
    })
}

fn answers<D: Lifecycle>(device: D) -> Result<String, String> {
    let inactive = Unconfigured::new(device).configure().map_err(|f| f.error.to_string())?;
    // What a unit is, it says once the link is up.
    let info = inactive.info();
    inactive.finalize().map_err(|f| f.error.to_string())?;
    Ok(format!("answers: {} (serial {}, firmware {})", info.model, info.serial, info.firmware))
}

pub fn run(args: &DevicesArgs, global: &Global) -> Result<ExitCode> {
    let rig = load(args, global)?;
    println!("rig {} ({}), calibration {}", rig.rig.name, rig.source, rig.rig.calibration_sha256);
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let sim = vilcap_sim::build_sim_rig(&rig.rig, 0, PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, clock.clone());
    let mut rows: Vec<(String, String, Result<String, String>)> = Vec::new();
    let pt = &rig.rig.pan_tilt;
    let wire = WireLog::disabled();
    rows.push((
        "pan_tilt".into(),
        format!("{:?}", pt.driver),
        match vilcap::real_devices::pan_tilt(&rig.rig, &clock, &wire) {
            Ok(Some(device)) => answers(device),
            Ok(None) => answers(sim.pan_tilt),
            Err(e) => Err(e.to_string()),
        },
    ));
    rows.push((
        "projector".into(),
        format!("{:?}", rig.rig.projector.driver),
        match vilcap::real_devices::projector(&rig.rig, &clock) {
            Ok(Some(device)) => answers(device),
            Ok(None) => answers(sim.projector),
            Err(e) => Err(e.to_string()),
        },
    ));
    for (spec, cam) in rig.rig.cameras.iter().zip(sim.cameras) {
        rows.push((
            format!("camera {}", spec.name),
            format!("{:?}", spec.driver),
            match spec.driver {
                CameraDriver::Sim => answers(cam),
                d => Err(format!("no {d:?} camera driver in this build yet (address {:?})", spec.address)),
            },
        ));
    }
    let mut all_ok = true;
    for (what, driver, status) in &rows {
        match status {
            Ok(s) => println!("  ok    {what:<14} {driver:<10} {s}"),
            Err(s) => {
                all_ok = false;
                println!("  FAIL  {what:<14} {driver:<10} {s}");
            }
        }
    }
    Ok(if all_ok { ExitCode::SUCCESS } else { ExitCode::from(crate::cli::exit::FAILED) })
}
