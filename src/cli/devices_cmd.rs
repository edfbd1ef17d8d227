//! `vilcap devices`: what a rig file names, and whether each device answers.

use crate::cli::args::{DevicesArgs, Global};
use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use vilcap::embedded::{SIM_CALIBRATION, SIM_RIG, SIM_RIG_NAME};
use vilcap_api::{Clock, Lifecycle, PanTiltPosition, Unconfigured, WallClock};
use vilcap_scene::rig::{CameraDriver, PanTiltDriver, ProjectorDriver};
use vilcap_scene::LoadedRig;

fn load(args: &DevicesArgs, global: &Global) -> Result<LoadedRig> {
    Ok(match &args.rig {
        None => LoadedRig::from_embedded(SIM_RIG_NAME, SIM_RIG, SIM_CALIBRATION)?,
        Some(r) if r.ends_with(".toml") || r.contains('/') => LoadedRig::load(Path::new(r))?,
        Some(name) => LoadedRig::load(&global.calibration_root.join(name).join("rig.toml"))?,
    })
}

/// Whether a serial port can be opened for reading and writing, with the reason named.
fn probe_serial(port: &str) -> Result<String, String> {
    let path = PathBuf::from(port);
    if !path.exists() {
        return Err(format!("{port} does not exist (is the unit plugged in? list /dev/serial/by-id/)"));
    }
    match std::fs::OpenOptions::new().read(true).write(true).open(&path) {
        Ok(_) => Ok(format!("{port} opens; the protocol driver arrives with the pan/tilt driver issue")),
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => Err(format!(
            "{port}: permission denied: add this user to the group owning it (usually `dialout`: sudo usermod -aG dialout $USER, then log in again)"
        )),
        Err(e) => Err(format!("{port}: {e}")),
    }
}

fn answers<D: Lifecycle>(device: D) -> Result<String, String> {
    let info = device.info();
    let inactive = Unconfigured::new(device).configure().map_err(|f| f.error.to_string())?;
    inactive.finalize().map_err(|f| f.error.to_string())?;
    Ok(format!("answers: {} (serial {}, firmware {})", info.model, info.serial, info.firmware))
}

pub fn run(args: &DevicesArgs, global: &Global) -> Result<ExitCode> {
    let rig = load(args, global)?;
    println!("rig {} ({}), calibration {}", rig.rig.name, rig.source, rig.rig.calibration_sha256);
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let sim = vilcap_sim::build_sim_rig(&rig.rig, 0, PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, clock);
    let mut rows: Vec<(String, String, Result<String, String>)> = Vec::new();
    let pt = &rig.rig.pan_tilt;
    rows.push((
        "pan_tilt".into(),
        format!("{:?}", pt.driver),
        match pt.driver {
            PanTiltDriver::Sim => answers(sim.pan_tilt),
            _ => probe_serial(pt.port.as_deref().unwrap_or("")),
        },
    ));
    rows.push((
        "projector".into(),
        format!("{:?}", rig.rig.projector.driver),
        match rig.rig.projector.driver {
            ProjectorDriver::Sim => answers(sim.projector),
            d => Err(format!("no {d:?} projector driver in this build yet")),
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
