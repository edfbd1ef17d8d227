//! `vilcap view RUN [--view AZ,EL] [--size WxH] [--overlay] [--screenshot FILE.png]`:
//! the SLF viewer (vilcap-viewer) on a run's SLF, in a window that follows the capture,
//! or one frame drawn offscreen through the same pipeline into a PNG. `--overlay` (`p`
//! in the window) shows ψ from the file, or the sampling density where it holds none;
//! the screenshot's line says which.

use crate::cli::args::ViewArgs;
use anyhow::{anyhow, bail, Context, Result};
use std::process::ExitCode;
use std::time::Duration;
use vilcap_viewer::{slf_folder, run_window, Loaded, Offscreen, OrbitView, ViewState, WindowOptions};


/// `WxH` in pixels.
fn parse_size(text: &str) -> Result<(u32, u32)> {
    let bad = || anyhow!("--size {text}: expected WIDTHxHEIGHT in pixels, each within 8–8192 (e.g. 960x720)");
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if !((8..=8192).contains(&w) && (8..=8192).contains(&h)) {
        return Err(bad());
    }
    Ok((w, h))
}

pub fn run(args: &ViewArgs) -> Result<ExitCode> {
    let (azimuth_rad, elevation_rad) = crate::cli::render_cmd::parse_view(&args.view)?;
    let size = parse_size(&args.size)?;
    if !(args.distance_rel.is_finite() && args.distance_rel > 1.2) {
        bail!("--distance-rel {}: the camera must be outside the object (more than 1.2 bounding radii)", args.distance_rel);
    }
    if let Some(e) = args.exposure {
        if !(e.is_finite() && e > 0.0) {
            bail!("--exposure {e}: must be a positive number");
        }
    }
    if !args.run.is_dir() {
        bail!("{}: no such run or SLF folder", args.run.display());
    }
    let folder = slf_folder(&args.run);
    let state = ViewState { view: OrbitView { azimuth_rad, elevation_rad, distance_rel: args.distance_rel }, exposure: args.exposure, overlay: args.overlay };
    if let Some(png) = &args.screenshot {
        let loaded = Loaded::read(&folder)?;
        let mut offscreen = Offscreen::new(size.0, size.1).context("opening the GPU for the offscreen frame")?;
        let (rgb, info) = offscreen.render(Some(&loaded), &state)?;
        image::save_buffer(png, &rgb, size.0, size.1, image::ColorType::Rgb8).with_context(|| format!("writing {}", png.display()))?;
        println!(
            "{}: sequence {}, {} images, from azimuth {:.1}°, elevation {:.1}°, exposure {:.4}, overlay: {}, on {} ({:?})",
            png.display(),
            loaded.snapshot.sequence,
            loaded.snapshot.images,
            azimuth_rad.to_degrees(),
            elevation_rad.to_degrees(),
            info.exposure,
            info.overlay.describe(),
            offscreen.gpu.adapter_info.name,
            offscreen.gpu.adapter_info.backend
        );
        return Ok(ExitCode::SUCCESS);
    }
    // A capture may not have written its first snapshot yet: open and wait for it.
    let (initial, initial_problem) = match Loaded::read(&folder) {
        Ok(l) => (Some(l), None),
        Err(e) => {
            eprintln!("vilcap view: {e}; waiting for it");
            (None, Some(e.to_string()))
        }
    };
    run_window(WindowOptions { folder, initial, initial_problem, size, state, poll_interval: Duration::from_millis(500) })?;
    Ok(ExitCode::SUCCESS)
}
