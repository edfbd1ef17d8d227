//! `frame_code_effect_over_noise`: how much the frame code's light changes what a
//! camera sees of everything but the witness card, in units of that pixel's noise.
//!
//! On the twin rig (calibration/twin/rig.toml, the dry run's renderer preset), at the
//! pose pan = tilt = 0, camera 0 renders the full-white frame and the black frame, each
//! with the code light on and off (`RenderRequest::code_light`). Radiance becomes
//! electrons as the twin camera makes them (× the white signal, × the vignetting
//! `V(u)`, mono: the channels' mean) at the exposure that puts the brightest object
//! pixel of the white image at 70 % of the full well; the noise is the sensor model's
//! photon + dark + read σ of the code-off image. The figure is the largest
//! `|e_on − e_off| / σ` over every pixel outside the card's cells and over both frames.
//! The code reaches the object only through the lens flare, so this is the flare's
//! share of the lit cells' light.

use crate::twin_world::{twin_renderer, TwinRenderOptions};
use vilcap_api::{FrameContent, ProjectorFrame};
use vilcap_scene::LoadedRig;
use vilcap_twin::devices::{RenderRequest, SceneRenderer, TwinCameraConfig};

pub const TWIN_RIG_NAME: &str = "embedded:calibration/twin/rig.toml";
pub const TWIN_RIG: &str = include_str!("../../calibration/twin/rig.toml");
pub const TWIN_CALIBRATION: &[u8] = include_bytes!("../../calibration/twin/calibration.toml");
/// The brightest object pixel of the white image, as a share of the full well.
pub const WHITE_PEAK_WELL_FRACTION: f64 = 0.7;
/// A code with half its bits set; Manchester lights as many cells for every code.
pub const FRAME_CODE: u64 = 0x5A;

#[derive(Debug, Clone, PartialEq)]
pub struct CodeEffect {
    /// max |Δe| / σ over the pixels outside the card and the two frames.
    pub effect_over_noise_sigma: f64,
    pub exposure_secs: f64,
    /// The largest |Δe| itself (white or black frame), electrons.
    pub max_difference_electrons: f64,
    pub pixels_compared: usize,
}

pub fn frame_code_effect() -> Result<CodeEffect, String> {
    let rig = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    let world = rig.world.as_ref().ok_or("the twin rig has no [world]")?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let renderer = twin_renderer(&rig.rig, world, &TwinRenderOptions::dry_run(), threads)?;
    let code = renderer.code_light().ok_or("the twin rig shows no frame code ([sync])")?;
    let spec = rig.rig.cameras.first().ok_or("the twin rig has no camera")?;
    let view = code.views.first().and_then(|v| v.as_ref()).ok_or("camera 0 does not see the card")?;
    let physics = rig.rig.simulation.clone().ok_or("the twin rig has no [simulation]")?;
    let mut camera = TwinCameraConfig::from_rig(spec, &physics, 0, 0)?;
    camera.vignetting_at_corner = world.spec.cameras.get(&spec.name).map_or(0.0, |o| o.vignetting_corner_fraction);
    let pose = world.world_from_board(0.0, 0.0);
    let (w, h) = (rig.rig.projector.width_px, rig.rig.projector.height_px);
    let render = |v: f32, code_light: bool| {
        let frame = ProjectorFrame { frame_code: FRAME_CODE, width: w, height: h, content: FrameContent::Uniform([v; 3]) };
        renderer.render(&RenderRequest { camera_index: 0, world_from_board: &pose, screen: Some(&frame), code_light })
    };
    let width = spec.width_px;
    let outside_card = |i: usize| !view.cells.iter().any(|c| c.contains(i as u32 % width, i as u32 / width));
    // Photo-electrons per second of each pixel, as the twin camera makes them (mono).
    let rate = |radiance: &[f64; 3], i: usize| {
        (radiance[0] + radiance[1] + radiance[2]) / 3.0 * camera.flat_field_at(i as u32 % width, i as u32 / width) * camera.white_signal_electrons_per_sec
    };
    let white_off = render(1.0, false)?;
    let mask = renderer.object_mask(0, &pose)?;
    let peak_rate = white_off.pixels().iter().enumerate().filter(|(i, _)| mask[*i] && outside_card(*i)).map(|(i, p)| rate(p, i)).fold(0.0, f64::max);
    if !(peak_rate > 0.0) {
        return Err("the white frame does not light the object".into());
    }
    let exposure_secs = WHITE_PEAK_WELL_FRACTION * camera.sensor.full_well_electrons / peak_rate;
    let (mut effect, mut max_diff, mut compared) = (0.0f64, 0.0f64, 0usize);
    for (v, off) in [(1.0, white_off), (0.0, render(0.0, false)?)] {
        let on = render(v, true)?;
        for (i, (a, b)) in on.pixels().iter().zip(off.pixels()).enumerate().filter(|(i, _)| outside_card(*i)) {
            let (e_on, e_off) = (rate(a, i) * exposure_secs, rate(b, i) * exposure_secs);
            let sigma = camera.sensor.noise_sigma_electrons(e_off, exposure_secs);
            effect = effect.max((e_on - e_off).abs() / sigma);
            max_diff = max_diff.max((e_on - e_off).abs());
            compared += 1;
        }
    }
    Ok(CodeEffect { effect_over_noise_sigma: effect, exposure_secs, max_difference_electrons: max_diff, pixels_compared: compared })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flare makes the code's effect non-zero, and far below the noise.
    #[test]
    fn the_code_light_is_far_below_the_noise_outside_the_card() {
        let e = frame_code_effect().unwrap();
        eprintln!("{e:?}");
        assert_eq!(e.pixels_compared, 2 * (1024 * 768 - 16 * 12 * 12));
        assert!(e.max_difference_electrons > 0.0, "{e:?}");
        assert!(e.effect_over_noise_sigma > 0.0 && e.effect_over_noise_sigma < 0.2, "{e:?}");
        assert!(e.exposure_secs > 1e-4 && e.exposure_secs < 2.0, "{e:?}");
    }
}
