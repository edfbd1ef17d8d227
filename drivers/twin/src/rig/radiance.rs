//! The screen as the light: per projector pixel, the camera-RGB radiance it emits
//! toward the object (Lambertian screen, so toward any direction),
//!
//! ```text
//! L_s(p) = S[ G(p) · M · g(v(p)) + L_black(p) + L_flare(p) ]
//! G(p)       = ρ(s(p)) · Ā / A(p)          (A: the pixel's footprint area, Ā their mean)
//! L_black(p) = G(p) · M · leak             (black switch)
//! L_flare(p) = k_flare · G(p) · mean_q M · g(v(q))   (flare switch)
//! S          = (1 − a) I + a · blur_σ      (spreading switch; within each panel)
//! ```
//!
//! Equal flux per pixel, so G carries keystone and fall-off. Pixels off the screen
//! emit nothing. The rig-ideal input skips all of this: its radiance is given.

use std::sync::Arc;

use vilcap_scene::calibration::Channel;

use super::error::{invalid, RigError};
use super::screen::{reflectance_at, ScreenFootprints};
use super::vecm::inv_point;
use super::world::RigWorld;

/// What the projector is told to show.
#[derive(Debug, Clone, PartialEq)]
pub enum DriveFrame {
    /// One drive value (RGB in [0, 1]) on every pixel.
    Uniform([f64; 3]),
    /// One per projector pixel, row-major.
    Image { width_px: u32, height_px: u32, drive_rgb: Vec<[f64; 3]> },
}

/// Per projector pixel, camera-RGB radiance (relative units), with the footprints.
#[derive(Debug, Clone)]
pub struct ScreenRadiance {
    pub footprints: Arc<ScreenFootprints>,
    /// Row-major; zero where a pixel misses the screen.
    pub radiance_rel: Vec<[f64; 3]>,
}

impl ScreenRadiance {
    pub fn width_px(&self) -> u32 {
        self.footprints.width_px
    }
    pub fn height_px(&self) -> u32 {
        self.footprints.height_px
    }
    pub fn at(&self, x: u32, y: u32) -> [f64; 3] {
        if x >= self.width_px() || y >= self.height_px() {
            return [0.0; 3];
        }
        self.radiance_rel[(y * self.width_px() + x) as usize]
    }

    /// Rig-ideal: the intended screen radiance given directly (no g, M, black, flare or
    /// spreading). Refuses a wrong size and negative or non-finite values.
    pub fn intended(footprints: Arc<ScreenFootprints>, radiance_rel: Vec<[f64; 3]>) -> Result<ScreenRadiance, RigError> {
        let (w, h) = (footprints.width_px, footprints.height_px);
        if radiance_rel.len() != (w * h) as usize {
            return Err(invalid("radiance_rel", radiance_rel.len(), format!("needs one value per projector pixel ({w} × {h} = {})", w * h)));
        }
        if let Some(i) = radiance_rel.iter().position(|v| !v.iter().all(|c| c.is_finite() && *c >= 0.0)) {
            return Err(invalid(format!("radiance_rel[{i}]"), radiance_rel[i], "screen radiance is finite and ≥ 0"));
        }
        let radiance_rel = radiance_rel.iter().zip(&footprints.pixels).map(|(l, f)| if f.is_some() { *l } else { [0.0; 3] }).collect();
        Ok(ScreenRadiance { footprints, radiance_rel })
    }
}

/// G(p) for every pixel (0 off the screen).
pub fn flat_field(world: &RigWorld, footprints: &ScreenFootprints) -> Vec<f64> {
    footprints
        .pixels
        .iter()
        .map(|f| match f {
            Some(f) if f.full_area_m2 > 0.0 => {
                let panel = &world.screen.panels[f.panel as usize];
                let q = inv_point(&panel.world_from_panel, f.centre_m);
                reflectance_at(&world.screen.reflectance, f.panel as usize, [q[0], q[1]]) * footprints.mean_full_area_m2 / f.full_area_m2
            }
            _ => 0.0,
        })
        .collect()
}

fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// L_s for a drive frame (module doc).
pub fn screen_radiance(world: &RigWorld, footprints: &Arc<ScreenFootprints>, gain: &[f64], frame: &DriveFrame) -> Result<ScreenRadiance, RigError> {
    let (w, h) = (footprints.width_px, footprints.height_px);
    let n = (w * h) as usize;
    let check = |i: usize, v: &[f64; 3]| {
        if v.iter().all(|c| (0.0..=1.0).contains(c)) {
            Ok(())
        } else {
            Err(invalid(format!("drive_rgb[{i}]"), v, "drive values are in [0, 1]"))
        }
    };
    let p = &world.projector;
    let channels = [Channel::Red, Channel::Green, Channel::Blue];
    let g = |v: [f64; 3]| [0, 1, 2].map(|k| p.response.forward(channels[k], v[k]));
    let m = &p.mixing_camera_from_projector;
    // M g(v) per pixel (before G).
    let light: Vec<[f64; 3]> = match frame {
        DriveFrame::Uniform(v) => {
            check(0, v)?;
            vec![mat_vec(m, g(*v)); n]
        }
        DriveFrame::Image { width_px, height_px, drive_rgb } => {
            if (*width_px, *height_px) != (w, h) || drive_rgb.len() != n {
                return Err(RigError::Size { what: "drive frame", got_w: *width_px, got_h: *height_px, want_w: w, want_h: h });
            }
            drive_rgb.iter().enumerate().map(|(i, v)| check(i, v).map(|_| mat_vec(m, g(*v)))).collect::<Result<_, _>>()?
        }
    };
    let black = if p.black_enabled { mat_vec(m, p.black_leak_rel) } else { [0.0; 3] };
    let flare = if p.flare.enabled {
        // The frame's mean light over all pixels (the lens sees the whole image).
        let mean = light.iter().fold([0.0; 3], |a, l| [a[0] + l[0], a[1] + l[1], a[2] + l[2]]).map(|s| s / n as f64);
        mean.map(|c| c * p.flare.fraction_rel)
    } else {
        [0.0; 3]
    };
    let mut radiance: Vec<[f64; 3]> = light.iter().zip(gain).map(|(l, gp)| [0, 1, 2].map(|c| gp * (l[c] + black[c] + flare[c]))).collect();
    let s = &world.screen.spreading;
    if s.enabled && s.fraction_rel > 0.0 && footprints.mean_full_area_m2 > 0.0 {
        let sigma_px = s.sigma_m / footprints.mean_full_area_m2.sqrt();
        radiance = super::spread::spread(&radiance, footprints, sigma_px, s.fraction_rel);
    }
    Ok(ScreenRadiance { footprints: footprints.clone(), radiance_rel: radiance })
}
