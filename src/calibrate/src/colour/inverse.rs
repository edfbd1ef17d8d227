//! The inverse the compositing shader applies (`shaders/compose.wgsl`, and its CPU
//! reference `vilcap_illumination::compose`): camera light above black → primaries in
//! showable units `q = D⁻¹ M⁻¹ t` (`D` the diagonal of `g(1) − g(0)`, since `M` mixes
//! `g` itself) → drives `g⁻¹(g(0) + q (g(1) − g(0)))`. Here in f64 and continuous (the
//! shader's 8-bit floor and the split of the residual over levels are the levels'
//! business): the point is that a fitted calibration, inverted this way and shown by the
//! real projector, gives back the light asked for.

use crate::error::CalibrateError;
use nalgebra::Vector3;
use vilcap_scene::calibration::{Channel, Mixing, ProjectorResponse, DRIVE_LEVELS};

const CHANNELS: [Channel; 3] = [Channel::Red, Channel::Green, Channel::Blue];

/// Drives for one wanted colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourDrives {
    /// `q` per primary: showable units (0 black, 1 full drive).
    pub primaries_rel: [f64; 3],
    /// In `[0, 1]`.
    pub drive_rgb: [f64; 3],
    /// The primary needed less than black (out of gamut) or more than full drive.
    pub clipped: [bool; 3],
}

/// `q = D⁻¹ M⁻¹ t` for camera light `t` above black (counts/s at `G = 1`, the units of `M`).
pub fn primaries_from_camera(mixing: &Mixing, response: &ProjectorResponse, camera_counts_per_sec_rgb: [f64; 3]) -> Result<[f64; 3], CalibrateError> {
    let m_inv = mixing.projector_from_camera().ok_or_else(|| CalibrateError::Unphysical { quantity: "mixing", reason: "singular: M⁻¹ does not exist".into() })?;
    let u = m_inv * Vector3::from(camera_counts_per_sec_rgb);
    let mut q = [0.0; 3];
    for c in 0..3 {
        let t = response.table(CHANNELS[c]);
        let span = t.get(DRIVE_LEVELS - 1).zip(t.first()).map(|(hi, lo)| hi - lo).unwrap_or(0.0);
        if !(span > 0.0) {
            return Err(CalibrateError::Unphysical { quantity: "projector response", reason: format!("primary {c}: full drive shows no more than black") });
        }
        q[c] = u[c] / span;
    }
    Ok(q)
}

/// The drives that show camera light `t` above black (module doc).
pub fn drives_for_camera_light(mixing: &Mixing, response: &ProjectorResponse, camera_counts_per_sec_rgb: [f64; 3]) -> Result<ColourDrives, CalibrateError> {
    let q = primaries_from_camera(mixing, response, camera_counts_per_sec_rgb)?;
    let mut drive_rgb = [0.0; 3];
    let mut clipped = [false; 3];
    for c in 0..3 {
        let t = response.table(CHANNELS[c]);
        let (lo, hi) = (t[0], t[DRIVE_LEVELS - 1]);
        let d = response.inverse(CHANNELS[c], lo + q[c] * (hi - lo));
        drive_rgb[c] = d.drive;
        clipped[c] = d.clipped;
    }
    Ok(ColourDrives { primaries_rel: q, drive_rgb, clipped })
}
