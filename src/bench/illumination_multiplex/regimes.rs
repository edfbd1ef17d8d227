//! The three noise regimes on the twin, and the noise model each is predicted with.
//!
//! One scene (scene.rs), three ways of seeing it: a brightness `κ` (electrons per
//! second per unit of rendered radiance: lamp power, aperture and gain together) and
//! the camera's longest exposure. The noise model is the twin sensor's *true*
//! calibration (photon transfer and dark model), as a calibrated rig would have it.

use vilcap_multiplex::{HdrTarget, NoiseModel, PixelSample, UnknownSpace};
use vilcap_twin::sensor::SensorModel;

use super::measure::measured_pixel_count;
use super::scene::{Components, LEVEL_MAX, LEVEL_MIN};

/// Expected electrons of the brightest sample at most this share of the full well
/// (the prediction's saturation cut; the rest is room for shot noise).
pub const FULL_WELL_FILL_FRACTION: f64 = 0.8;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegimeKind {
    /// A dim scene at a short exposure: read noise dominates every frame.
    ReadLimited,
    /// A bright scene: photon noise dominates, exposures cut by saturation.
    PhotonLimited,
    /// A clear sky: a sparse top level with the sun in region `SUN_REGION`, whose
    /// glossy highlight saturates the top level's all-regions frame.
    Highlight,
}

impl RegimeKind {
    pub const ALL: [RegimeKind; 3] = [RegimeKind::ReadLimited, RegimeKind::PhotonLimited, RegimeKind::Highlight];

    pub fn slug(self) -> &'static str {
        match self {
            RegimeKind::ReadLimited => "read_limited",
            RegimeKind::PhotonLimited => "photon_limited",
            RegimeKind::Highlight => "highlight",
        }
    }

    /// `κ`, electrons/s per unit of rendered radiance.
    fn electrons_per_sec_per_radiance_rel(self) -> f64 {
        match self {
            RegimeKind::ReadLimited => 9.0e5,
            RegimeKind::PhotonLimited => 1.0e7,
            RegimeKind::Highlight => 8.0e6,
        }
    }

    fn max_exposure_secs(self) -> f64 {
        match self {
            RegimeKind::ReadLimited => 0.05,
            RegimeKind::PhotonLimited | RegimeKind::Highlight => 0.2,
        }
    }
}

/// What one regime predicts with and measures from.
pub struct Regime {
    pub kind: RegimeKind,
    pub target: HdrTarget,
    pub noise: NoiseModel,
    /// One per pooled pixel: its rate from each unknown and from the black projector.
    pub samples: Vec<PixelSample>,
}

/// The twin sensor's true noise in the multiplexing crate's terms. The full well is
/// the smaller of the photosite's and the ADC's top (`(2^bits − 1 − pedestal) K`):
/// the reference sensor's ADC clips first.
pub fn noise_model(sensor: &SensorModel, max_exposure_secs: f64) -> NoiseModel {
    let transfer = sensor.photon_transfer();
    let k = transfer.electrons_per_count;
    let adc_top_e = (f64::from(sensor.saturation_counts()) - sensor.pedestal_counts) * k;
    NoiseModel {
        dark_current_e_per_s: sensor.dark_model().dark_current_counts_per_sec * k,
        read_noise_e: transfer.read_noise_electrons,
        electrons_per_count: k,
        full_well_e: transfer.full_well_electrons.min(adc_top_e),
        max_exposure_secs,
        full_well_fill_fraction: FULL_WELL_FILL_FRACTION,
    }
}

pub fn regime(kind: RegimeKind, components: &Components, sensor: &SensorModel) -> Result<Regime, String> {
    let space = UnknownSpace::new(components.region_count, LEVEL_MIN, LEVEL_MAX).map_err(|e| e.to_string())?;
    // Every region's full scale is the same (one unit of drive pattern), so
    // all-regions-per-level designs can make H: c_{l,L} = 10^L.
    let target = HdrTarget::new(space, &vec![1.0; components.region_count]).map_err(|e| e.to_string())?;
    let top = match kind {
        RegimeKind::ReadLimited | RegimeKind::PhotonLimited => &components.top_dense,
        RegimeKind::Highlight => &components.top_sparse_with_sun,
    };
    let kappa = kind.electrons_per_sec_per_radiance_rel();
    // The pool is what the sensor measures (a whole number of packed rows), so the
    // prediction averages over exactly the measured pixels.
    let pooled = measured_pixel_count(components.pixels.len());
    let samples = (0..pooled)
        .map(|p| PixelSample {
            component_rates_e_per_s: (0..space.unknown_count())
                .map(|u| {
                    let unknown = space.unknown(u).expect("u < unknown_count");
                    let images = if unknown.level == LEVEL_MIN { &components.base } else { top };
                    kappa * images[unknown.region][p]
                })
                .collect(),
            black_rate_e_per_s: kappa * components.black[p],
        })
        .collect();
    Ok(Regime { kind, target, noise: noise_model(sensor, kind.max_exposure_secs()), samples })
}
