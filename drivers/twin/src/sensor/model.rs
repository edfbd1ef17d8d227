//! The sensor's parameters and the calibration they imply. The twin knows its camera
//! exactly, so what these functions return is the *true* calibration, written in the
//! same types the calibration suite fills with measured values; a capture run on the
//! twin is judged against these.

use super::bayer::BayerPattern;
use super::error::SensorError;
use super::response::Response;
use vilcap_scene::calibration::{CameraResponse, DarkModel, PhotonTransfer, DARK_FORMAT_VERSION, PHOTON_TRANSFER_FORMAT_VERSION};

#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    /// η: electrons per incident photon.
    pub quantum_efficiency: f64,
    /// K at 0 dB gain; the gain divides it (`effective_electrons_per_count`).
    pub electrons_per_count: f64,
    /// σ_read, added in the readout chain after the photosite's charge.
    pub read_noise_electrons: f64,
    pub full_well_electrons: f64,
    pub dark_current_electrons_per_sec: f64,
    /// Added before quantisation so that read noise below zero is not clipped.
    pub pedestal_counts: f64,
    /// Significant bits of the ADC (1..=16; the container is 16-bit).
    pub bit_depth: u32,
    /// Analogue gain, `20 log10` of the factor (the convention of GenICam `Gain` in dB).
    pub gain_db: f64,
    pub response: Response,
    /// `None` for a mono sensor.
    pub bayer: Option<BayerPattern>,
}

impl SensorModel {
    /// A 12-bit machine-vision camera with round numbers, used by the noise figure and
    /// the tests. K is chosen so that the ADC saturates just before the full well
    /// (10 000 e / 2.4 e per count + 64 > 4095), as a camera maker would set it.
    pub fn reference() -> SensorModel {
        SensorModel {
            quantum_efficiency: 0.6,
            electrons_per_count: 2.4,
            read_noise_electrons: 5.0,
            full_well_electrons: 10_000.0,
            dark_current_electrons_per_sec: 20.0,
            pedestal_counts: 64.0,
            bit_depth: 12,
            gain_db: 0.0,
            response: Response::Identity,
            bayer: None,
        }
    }

    pub fn validate(&self) -> Result<(), SensorError> {
        let bad = |field, value, reason: &str| Err(SensorError::Parameter { field, value, reason: reason.into() });
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        if !(positive(self.quantum_efficiency) && self.quantum_efficiency <= 1.0) {
            return bad("quantum_efficiency", self.quantum_efficiency, "must be in (0, 1]");
        }
        if !positive(self.electrons_per_count) {
            return bad("electrons_per_count", self.electrons_per_count, "must be positive and finite");
        }
        if !non_negative(self.read_noise_electrons) {
            return bad("read_noise_electrons", self.read_noise_electrons, "must be finite and not negative");
        }
        // The Poisson sampler takes means up to 1.8e19; a full well near that is not a
        // camera, and bounding it keeps every clipped draw exact.
        if !(positive(self.full_well_electrons) && self.full_well_electrons < 1e15) {
            return bad("full_well_electrons", self.full_well_electrons, "must be positive and below 1e15");
        }
        if !non_negative(self.dark_current_electrons_per_sec) {
            return bad("dark_current_electrons_per_sec", self.dark_current_electrons_per_sec, "must be finite and not negative");
        }
        if !(1..=16).contains(&self.bit_depth) {
            return bad("bit_depth", self.bit_depth as f64, "must be 1 to 16 (a 16-bit container)");
        }
        if !(non_negative(self.pedestal_counts) && self.pedestal_counts < self.saturation_counts() as f64) {
            return bad("pedestal_counts", self.pedestal_counts, "must be at least 0 and below the saturation count");
        }
        // ±100 dB is far beyond any sensor and keeps 10^(dB/20) finite and non-zero.
        if !(self.gain_db.is_finite() && self.gain_db.abs() <= 100.0) {
            return bad("gain_db", self.gain_db, "must be finite and within ±100 dB");
        }
        self.response.validate()
    }

    /// The largest count the ADC can give, `2^bits − 1` (bit depth clamped to 1..=16 so
    /// that an unvalidated model cannot overflow the shift).
    pub fn saturation_counts(&self) -> u16 {
        ((1u32 << self.bit_depth.clamp(1, 16)) - 1) as u16
    }

    pub fn gain_linear(&self) -> f64 {
        10f64.powf(self.gain_db / 20.0)
    }

    /// `K_eff = K / gain`: electrons per count at this gain (more gain, fewer electrons
    /// per count), as the plain simulator computes it.
    pub fn effective_electrons_per_count(&self) -> f64 {
        self.electrons_per_count / self.gain_linear()
    }

    /// Linear counts between the pedestal and the ADC's top: the scale of a Gamma curve.
    pub fn full_scale_counts(&self) -> f64 {
        self.saturation_counts() as f64 - self.pedestal_counts
    }

    /// The largest signal the camera reports, electrons: the full well or the ADC's
    /// range above the pedestal, whichever is less.
    pub fn capacity_electrons(&self) -> f64 {
        self.full_well_electrons.min(self.full_scale_counts() * self.effective_electrons_per_count())
    }

    /// True photon transfer at this model's gain: `electrons_per_count` is `K_eff`,
    /// because that is what a photon-transfer measurement at this gain would find.
    pub fn photon_transfer(&self) -> PhotonTransfer {
        PhotonTransfer {
            format_version: PHOTON_TRANSFER_FORMAT_VERSION,
            electrons_per_count: self.effective_electrons_per_count(),
            read_noise_electrons: self.read_noise_electrons,
            full_well_electrons: self.full_well_electrons,
        }
    }

    /// Mean dark signal of an exposure, in linear counts above the pedestal (the
    /// convention of `DarkModel`): `I_dark Δt / K_eff`. The twin has no residual offset.
    pub fn dark_counts(&self, exposure_secs: f64) -> f64 {
        self.dark_current_electrons_per_sec * exposure_secs.max(0.0) / self.effective_electrons_per_count()
    }

    /// The noise of one photosite's charge, in electrons, for a mean of `photo_electrons`
    /// over `exposure_secs`: photon shot noise, the dark current's shot noise and the
    /// read noise, `√(e_photo + I_dark Δt + σ_read²)` (as `expose` draws them; the
    /// quantisation's ~K/√12 and the full well's clip are left out).
    pub fn noise_sigma_electrons(&self, photo_electrons: f64, exposure_secs: f64) -> f64 {
        let dark = self.dark_current_electrons_per_sec * exposure_secs.max(0.0);
        (photo_electrons.max(0.0) + dark + self.read_noise_electrons * self.read_noise_electrons).sqrt()
    }

    /// True dark model: zero bias, the dark current in counts per second at this gain.
    pub fn dark_model(&self) -> DarkModel {
        DarkModel {
            format_version: DARK_FORMAT_VERSION,
            bias_counts: 0.0,
            dark_current_counts_per_sec: self.dark_current_electrons_per_sec / self.effective_electrons_per_count(),
            measured_exposures_secs: vec![],
            measured_dark_counts: vec![],
        }
    }

    /// True response in the calibration's type (see `Response::to_calibration`).
    pub fn camera_response(&self) -> Result<CameraResponse, SensorError> {
        self.response.to_calibration(self.full_scale_counts())
    }

    /// Mean counts the model predicts for a mean of `mean_electrons` (photo + dark) that
    /// does not clip: `f(e / K_eff) + pedestal`, before rounding (rounding is unbiased
    /// when the noise spans more than a count). Exact for Identity; for a curve it is
    /// `f` of the mean, which differs from the mean of `f` by the curve's bending.
    pub fn predicted_mean_counts(&self, mean_electrons: f64) -> Result<f64, SensorError> {
        let curve = self.response.curve(self.full_scale_counts())?;
        Ok(curve.forward(mean_electrons / self.effective_electrons_per_count()) + self.pedestal_counts)
    }
}
