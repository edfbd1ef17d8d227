//! `vilcap render SLF --view AZ,EL … --out DIR`: an SLF file rendered from given views,
//! headless (vilcap::slf_render), each to a linear EXR and a tone-mapped PNG preview.

use crate::cli::args::RenderArgs;
use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;
use std::process::ExitCode;
use vilcap::slf_render::{orbit_camera, render};
use vilcap_scene::export::write_rgb_exr;
use vilcap_slf::format::read_snapshot;

/// `AZ,EL` in degrees, as radians (`vilcap render --view` and `vilcap view --view`).
pub fn parse_view(text: &str) -> Result<(f64, f64)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [az, el] = parts[..] else { bail!("--view {text}: expected AZIMUTH_DEG,ELEVATION_DEG") };
    let az: f64 = az.parse().map_err(|_| anyhow!("--view {text}: azimuth `{az}` is not a number"))?;
    let el: f64 = el.parse().map_err(|_| anyhow!("--view {text}: elevation `{el}` is not a number"))?;
    if !(az.is_finite() && (-90.0..=90.0).contains(&el)) {
        bail!("--view {text}: the elevation must be within ±90°");
    }
    Ok((az.to_radians(), el.to_radians()))
}

pub fn run(args: &RenderArgs) -> Result<ExitCode> {
    if !(args.size_px >= 8 && args.size_px <= 8192) {
        bail!("--size-px {}: must be within 8–8192", args.size_px);
    }
    if !(args.distance_rel.is_finite() && args.distance_rel > 1.2) {
        bail!("--distance-rel {}: the camera must be outside the object (more than 1.2 bounding radii)", args.distance_rel);
    }
    let views = args.views.iter().map(|v| parse_view(v)).collect::<Result<Vec<_>>>()?;
    let folder = vilcap_viewer::slf_folder(&args.slf);
    let snapshot = read_snapshot(&folder).with_context(|| format!("reading the SLF in {}", folder.display()))?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    for (k, (az, el)) in views.iter().enumerate() {
        let camera = orbit_camera(&snapshot, *az, *el, args.distance_rel, args.size_px).map_err(|e| anyhow!("view {k}: {e}"))?;
        let image = render(&snapshot, &camera).map_err(|e| anyhow!("view {k}: {e}"))?;
        let exr = args.out.join(format!("view-{k}.exr"));
        write_rgb_exr(&exr, image.width_px as usize, image.height_px as usize, &image.rgb).with_context(|| format!("writing {}", exr.display()))?;
        let png = args.out.join(format!("view-{k}.png"));
        let exposure = args.png_exposure.unwrap_or_else(|| auto_exposure(&image));
        write_png(&png, &image, exposure)?;
        let object = image.object.iter().filter(|o| **o).count();
        println!("view {k} (azimuth {:.1}°, elevation {:.1}°): {} ({object} object pixels, {} without data), {}", az.to_degrees(), el.to_degrees(), exr.display(), image.holes, png.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The exposure that maps the median of the object's lit pixels (green) to 1, which
/// Reinhard's curve shows at half brightness (the rule shared with the viewer).
fn auto_exposure(image: &vilcap::slf_render::SlfImage) -> f64 {
    vilcap_viewer::tonemap::auto_exposure(image.rgb.iter().map(|p| p[1]))
}

/// Reinhard's `x / (1 + x)` after the exposure, then sRGB's curve
/// (`vilcap_viewer::tonemap`, which the viewer's shader matches).
fn write_png(path: &Path, image: &vilcap::slf_render::SlfImage, exposure: f64) -> Result<()> {
    let bytes = vilcap_viewer::tonemap::rgb8(&image.rgb, exposure);
    image::save_buffer(path, &bytes, image.width_px, image.height_px, image::ColorType::Rgb8).with_context(|| format!("writing {}", path.display()))
}
