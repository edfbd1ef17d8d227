//! `L_black`: what a black projector still puts on the screen, in the camera's linear
//! RGB (counts per second of a pixel with `V = 1`). One value per channel, or a map per
//! projector pixel in a sidecar (channels R, G, B). It lights every frame, so it is
//! estimated and subtracted, never displayed away.

use super::error::{all_finite, check_version, Fault};
use super::sidecar::SidecarMap;
use serde::{Deserialize, Serialize};

pub const BLACK_LEVEL_FORMAT_VERSION: u32 = 1;
pub const BLACK_LEVEL_CHANNELS: &[&str] = &["R", "G", "B"];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlackLevel {
    pub format_version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniform_counts_per_sec_rgb: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<SidecarMap>,
}

impl BlackLevel {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, BLACK_LEVEL_FORMAT_VERSION, "black level")?;
        match (&self.uniform_counts_per_sec_rgb, &self.map) {
            (Some(rgb), None) => {
                all_finite("uniform_counts_per_sec_rgb", rgb)?;
                if rgb.iter().any(|v| *v < 0.0) {
                    return Err(Fault::invalid("uniform_counts_per_sec_rgb", "black light cannot be negative"));
                }
                Ok(())
            }
            (None, Some(map)) => map.validate(BLACK_LEVEL_CHANNELS).map_err(|f| f.under("map")),
            _ => Err(Fault::new(
                crate::input_error::InputErrorKind::Contradiction,
                "uniform_counts_per_sec_rgb",
                "give exactly one of `uniform_counts_per_sec_rgb` and `map`",
            )),
        }
    }

    /// Black light at projector pixel `(x, y)`.
    pub fn counts_per_sec_rgb_at(&self, x: u32, y: u32) -> Option<[f64; 3]> {
        match (&self.uniform_counts_per_sec_rgb, &self.map) {
            (Some(rgb), _) => Some(*rgb),
            (None, Some(m)) => Some([m.sample(0, x, y)? as f64, m.sample(1, x, y)? as f64, m.sample(2, x, y)? as f64]),
            _ => None,
        }
    }
}
