//! `S_l` per region: the largest screen radiance a level value of 1 can stand for in
//! region `l`, so that white (probe `(1, 1, 1)` through `C`) is showable at full scale
//! on every pixel of the region, its dimmest included. Per region, so a dim corner does
//! not hold the whole screen down (image-formation.md, Driving the projector).

use nalgebra::{Matrix3, Vector3};
use vilcap_scene::calibration::{Channel, ColourTransform, Mixing, ProjectorResponse};

use super::frame::ComposeError;
use super::screen_pixels::ScreenPixels;

/// `S_l` in camera counts/s for every region of `screen` (`None`-free: a region with no
/// pixel on the screen gets the largest scale of the others, and shows nothing anyway).
pub fn white_region_scales(screen: &ScreenPixels, mixing: &Mixing, response: &ProjectorResponse, colour: Option<&ColourTransform>) -> Result<Vec<f64>, ComposeError> {
    let m = Matrix3::from_fn(|r, c| mixing.camera_from_projector[r][c]);
    let m_inv = m.try_inverse().ok_or(ComposeError::SingularMixing)?;
    let c = colour.map_or_else(Matrix3::identity, |t| Matrix3::from_fn(|r, k| t.camera_from_probe[r][k]));
    let span = [Channel::Red, Channel::Green, Channel::Blue].map(|ch| {
        let t = response.table(ch);
        t[t.len() - 1] - t[0]
    });
    // Showable units needed per unit of S for white at G = 1.
    let need = m_inv * c * Vector3::new(1.0, 1.0, 1.0);
    let need = [need.x / span[0], need.y / span[1], need.z / span[2]];
    let per_unit_gain = need.iter().copied().fold(0.0f64, f64::max);
    if !(per_unit_gain > 0.0) {
        return Err(ComposeError::SingularMixing);
    }
    let mut scales = vec![f64::INFINITY; screen.regions.count()];
    for (i, &g) in screen.gain.iter().enumerate() {
        if g > 0.0 {
            let region = screen.region[i] as usize;
            scales[region] = scales[region].min(f64::from(g) / per_unit_gain);
        }
    }
    let largest = scales.iter().copied().filter(|s| s.is_finite()).fold(0.0f64, f64::max);
    if !(largest > 0.0) {
        return Err(ComposeError::Length { what: "screen pixels with a flat-field gain", found: 0, expected: 1 });
    }
    Ok(scales.into_iter().map(|s| if s.is_finite() { s } else { largest }).collect())
}
