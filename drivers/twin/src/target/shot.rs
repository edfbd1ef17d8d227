//! A reflectance image through the lens's light fall-off and the twin's sensor: the
//! frame a camera delivers of an evenly lit target.

use super::error::{parameter, TargetError};
use crate::sensor::{FrameStamp, Image, SensorModel};
use vilcap_api::Frame;

#[derive(Debug, Clone, PartialEq)]
pub struct TargetShot {
    pub sensor: SensorModel,
    pub exposure_secs: f64,
    /// Photons per second on a photosite at the image centre that sees reflectance 1.
    pub white_photons_per_sec: f64,
    /// `1 − V` at the image corners, falling off with the squared radius (as the twin's
    /// camera has it).
    pub vignetting_at_corner: f64,
    /// The exposure's noise seed: the frame depends on it, never on `threads`.
    pub seed: u64,
    pub threads: usize,
}

impl TargetShot {
    /// Photons per second on each photosite.
    pub fn irradiance(&self, reflectance: &Image<f64>) -> Result<Image<f64>, TargetError> {
        if !(self.white_photons_per_sec.is_finite() && self.white_photons_per_sec >= 0.0) {
            return Err(parameter("white_photons_per_sec", self.white_photons_per_sec, "must be finite and not negative"));
        }
        if !(self.vignetting_at_corner.is_finite() && (0.0..1.0).contains(&self.vignetting_at_corner)) {
            return Err(parameter("vignetting_at_corner", self.vignetting_at_corner, "must lie in [0, 1)"));
        }
        let (w, h) = (reflectance.width(), reflectance.height());
        let out = reflectance
            .pixels()
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let (col, row) = ((k % w as usize) as u32, (k / w as usize) as u32);
                r * crate::sensor::radial_flat_field(self.vignetting_at_corner, w, h, col, row) * self.white_photons_per_sec
            })
            .collect();
        Ok(Image::new(reflectance.width(), reflectance.height(), out)?)
    }

    /// The frame of `reflectance`, stamped `stamp`.
    pub fn frame(&self, reflectance: &Image<f64>, stamp: FrameStamp) -> Result<Frame, TargetError> {
        let raw = self.sensor.expose(&self.irradiance(reflectance)?, self.exposure_secs, self.seed, self.threads)?;
        Ok(self.sensor.to_frame(&raw, stamp)?)
    }
}
