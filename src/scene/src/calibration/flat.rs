//! Flat fields: the camera's `V(u)` (vignetting, per camera pixel) and the screen's
//! `G(p)` (fall-off, keystone, reflectance, per projector pixel, measured through the
//! sphere). Both are scalar, as in the model; the map lives in a sidecar.

use super::error::{check_version, Fault};
use super::sidecar::SidecarMap;
use serde::{Deserialize, Serialize};

pub const FLAT_FIELD_FORMAT_VERSION: u32 = 1;
pub const FLAT_FIELD_CHANNELS: &[&str] = &["Y"];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlatField {
    pub format_version: u32,
    /// Relative gain per pixel, channel `Y`.
    pub map: SidecarMap,
}

impl FlatField {
    pub fn new(width_px: u32, height_px: u32, gain: Vec<f32>) -> FlatField {
        FlatField { format_version: FLAT_FIELD_FORMAT_VERSION, map: SidecarMap::new(width_px, height_px, vec![("Y".into(), gain)]) }
    }

    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, FLAT_FIELD_FORMAT_VERSION, "flat field")?;
        self.map.validate(FLAT_FIELD_CHANNELS).map_err(|f| f.under("map"))?;
        if let Some((_, samples)) = self.map.image.channels.first() {
            if let Some(i) = samples.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(Fault::invalid("map", format!("pixel {i} has gain {}; gains are finite and not negative", samples[i])));
            }
        }
        Ok(())
    }

    /// Gain at pixel `(x, y)`.
    pub fn gain_at(&self, x: u32, y: u32) -> Option<f32> {
        self.map.sample(0, x, y)
    }
}
