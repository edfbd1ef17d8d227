//! Photon transfer: the conversion gain and the noise floor and ceiling, in electrons,
//! where the camera model puts its noise (`e = Poisson(…) + N(0, σ_read²)`, `z = f(e/K)`).

use super::error::{check_version, positive, Fault};
use serde::{Deserialize, Serialize};

pub const PHOTON_TRANSFER_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhotonTransfer {
    pub format_version: u32,
    /// `K`.
    pub electrons_per_count: f64,
    /// `σ_read`.
    pub read_noise_electrons: f64,
    pub full_well_electrons: f64,
}

impl PhotonTransfer {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, PHOTON_TRANSFER_FORMAT_VERSION, "photon transfer")?;
        positive("electrons_per_count", self.electrons_per_count)?;
        if !(self.read_noise_electrons.is_finite() && self.read_noise_electrons >= 0.0) {
            return Err(Fault::invalid("read_noise_electrons", "must be zero or positive"));
        }
        positive("full_well_electrons", self.full_well_electrons)?;
        if self.full_well_electrons <= self.read_noise_electrons {
            return Err(Fault::new(
                crate::input_error::InputErrorKind::Contradiction,
                "full_well_electrons",
                "full well is not above the read noise",
            ));
        }
        Ok(())
    }
}
