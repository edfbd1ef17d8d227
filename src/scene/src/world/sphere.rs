//! `[world.sphere]`: an optional mirrored sphere on the board (for the mirror-sphere
//! screen calibration), fixed in the board frame `B`. Its reflectance is chrome, given
//! either as Schlick `f0_fraction` per channel or as a complex index of refraction
//! `n_rel`, `k_rel` per channel (conductor Fresnel), not both.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorSphereSpec {
    pub centre_board_m: [f64; 3],
    pub radius_m: f64,
    /// Only `chrome`.
    #[serde(default = "chrome")]
    pub material: String,
    #[serde(default)]
    pub f0_fraction: Option<[f64; 3]>,
    #[serde(default)]
    pub n_rel: Option<[f64; 3]>,
    #[serde(default)]
    pub k_rel: Option<[f64; 3]>,
}

fn chrome() -> String {
    "chrome".into()
}

/// The sphere's reflectance, as checked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SphereMaterial {
    ChromeSchlick { f0: [f64; 3] },
    ChromeConductor { n: [f64; 3], k: [f64; 3] },
}

impl MirrorSphereSpec {
    /// For a checked spec: F0, or n and k.
    pub fn reflectance(&self) -> Option<SphereMaterial> {
        match (self.f0_fraction, self.n_rel, self.k_rel) {
            (Some(f0), None, None) => Some(SphereMaterial::ChromeSchlick { f0 }),
            (None, Some(n), Some(k)) => Some(SphereMaterial::ChromeConductor { n, k }),
            _ => None,
        }
    }
}
