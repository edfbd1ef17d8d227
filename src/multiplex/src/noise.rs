//! The camera noise model, in electrons (image-formation.md, What a camera sees), and
//! the pixel samples a prediction averages over.
//!
//! A frame's linearised rate `a_j` (electrons/s, dark- and black-subtracted) at a pixel
//! has variance `(Δt·(signal + black + dark) + σ_read² + K²/12) / Δt²`: Poisson on
//! every electron collected (the dark signal is subtracted but its shot noise stays),
//! read noise, and quantisation of `e / K` to whole counts.

/// The measured noise and limits of one camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    pub dark_current_e_per_s: f64,
    pub read_noise_e: f64,
    /// `K`: quantisation adds `K²/12` e².
    pub electrons_per_count: f64,
    pub full_well_e: f64,
    pub max_exposure_secs: f64,
    /// Saturation margin: a frame's exposure is cut so that the brightest sample's
    /// *expected* electrons stay at or below this fraction of the full well (e.g. 0.8),
    /// leaving room for its shot noise, the pedestal and pixel-to-pixel gain spread.
    pub full_well_fill_fraction: f64,
}

/// One pixel sample `p`: its rate from each unknown shown alone and from the black light.
#[derive(Debug, Clone, PartialEq)]
pub struct PixelSample {
    /// `r_{p,u}`, electrons/s when unknown `u` is shown (indexed as `UnknownSpace`).
    pub component_rates_e_per_s: Vec<f64>,
    /// `b_p`, electrons/s from the black projector (seen in every frame).
    pub black_rate_e_per_s: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum NoiseError {
    #[error("noise model: {field} = {value}: {reason}")]
    BadField {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("samples: none given")]
    NoSamples,
    #[error("samples[{sample}].component_rates_e_per_s: {given} rates for {expected} unknowns")]
    SampleLength {
        sample: usize,
        given: usize,
        expected: usize,
    },
    #[error("samples[{sample}].{field} = {value}: must be finite and ≥ 0")]
    BadSampleRate {
        sample: usize,
        field: String,
        value: f64,
    },
}

impl NoiseModel {
    pub fn validate(&self) -> Result<(), NoiseError> {
        let non_negative = [
            ("dark_current_e_per_s", self.dark_current_e_per_s),
            ("read_noise_e", self.read_noise_e),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(NoiseError::BadField {
                    field,
                    value,
                    reason: "must be finite and ≥ 0",
                });
            }
        }
        // K > 0 also keeps every frame's variance positive (K²/12 > 0).
        let positive = [
            ("electrons_per_count", self.electrons_per_count),
            ("full_well_e", self.full_well_e),
            ("max_exposure_secs", self.max_exposure_secs),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(NoiseError::BadField {
                    field,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        let fill = self.full_well_fill_fraction;
        if !(fill > 0.0 && fill <= 1.0) {
            return Err(NoiseError::BadField {
                field: "full_well_fill_fraction",
                value: fill,
                reason: "must be in (0, 1]",
            });
        }
        Ok(())
    }

    /// `σ_read² + K²/12`, e² per frame whatever its exposure.
    pub fn additive_variance_e2(&self) -> f64 {
        self.read_noise_e.powi(2) + self.electrons_per_count.powi(2) / 12.0
    }

    /// Variance of one frame's linearised rate, (e/s)², for `light_rate_e_per_s`
    /// (signal plus black; the dark current is added here).
    pub fn rate_variance(&self, light_rate_e_per_s: f64, exposure_secs: f64) -> f64 {
        let electrons = exposure_secs * (light_rate_e_per_s + self.dark_current_e_per_s);
        (electrons + self.additive_variance_e2()) / exposure_secs.powi(2)
    }
}

/// Samples exist, have one rate per unknown, and all rates are finite and ≥ 0.
pub fn validate_samples(samples: &[PixelSample], unknown_count: usize) -> Result<(), NoiseError> {
    if samples.is_empty() {
        return Err(NoiseError::NoSamples);
    }
    for (sample, s) in samples.iter().enumerate() {
        if s.component_rates_e_per_s.len() != unknown_count {
            return Err(NoiseError::SampleLength {
                sample,
                given: s.component_rates_e_per_s.len(),
                expected: unknown_count,
            });
        }
        let bad = |value: f64| !(value.is_finite() && value >= 0.0);
        if bad(s.black_rate_e_per_s) {
            return Err(NoiseError::BadSampleRate {
                sample,
                field: "black_rate_e_per_s".into(),
                value: s.black_rate_e_per_s,
            });
        }
        if let Some((u, &value)) = s
            .component_rates_e_per_s
            .iter()
            .enumerate()
            .find(|(_, r)| bad(**r))
        {
            return Err(NoiseError::BadSampleRate {
                sample,
                field: format!("component_rates_e_per_s[{u}]"),
                value,
            });
        }
    }
    Ok(())
}
