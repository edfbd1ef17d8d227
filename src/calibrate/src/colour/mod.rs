//! Projector colour (image-formation.md, The screen as the light): from uniform patches
//! of the screen measured by a camera in linear RGB, the per-primary response `g` (a
//! 256-entry table that keeps the low-end knee), the 3 × 3 mixing `M` to camera RGB, and
//! the black light `L_black`; the camera-from-probe transform `C` from reference colours;
//! and the inverse `g⁻¹ M⁻¹` the compositing shader applies, so a caller (and the tests)
//! can check that requests come back as asked. The seed's per-channel quadratic (§5.2.3)
//! is fitted beside `g` for comparison only: it cannot follow the knee.
//!
//! Conventions are the ones the compositor reads (`vilcap_scene::calibration`): the
//! table is `g(0) = 0`, `g(1) = 1` per primary, `M` carries the scale in camera counts
//! per second of a pixel with `V = 1` at screen flat field `G = 1`, and the black light
//! is separate (`L_black`), so the twin's true calibration and this estimate are
//! interchangeable.
//!
//! - `response.rs`: the raw response samples, the weighted monotone fit (pool adjacent
//!   violators), the table, the seed's quadratic.
//! - `mixing.rs`: `M` by weighted least squares over every patch (single primaries and
//!   mixtures), the additivity residual, `C` from reference colours.
//! - `chart.rs`: `C` from a colour chart on a tag mount: the chart's pose from its tags,
//!   each patch read through the calibrated camera model, `C` fitted and normalised.
//! - `inverse.rs`: camera light → primaries (`D⁻¹ M⁻¹`) → drives (`ĝ⁻¹`), as the shader.

// `!(x > 0.0)` refuses NaN along with the out-of-range values (as the scene crate does).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod chart;
mod inverse;
mod mixing;
pub(crate) mod response;

pub use chart::{unit_green_matrix_error, fit_chart, measure_chart, srgb8_to_linear, ChartFit, ChartImages, ChartMeasurement, ColourChart, PatchReading};
pub use inverse::{drives_for_camera_light, primaries_from_camera, ColourDrives};
pub use mixing::{fit_camera_from_probe, ProbeTransformFit};
pub use response::SeedQuadratic;

use crate::error::CalibrateError;
use vilcap_scene::calibration::{BlackLevel, Mixing, ProjectorResponse, BLACK_LEVEL_FORMAT_VERSION};

/// Fewest drive values per primary's ramp: the knee and the curve need a dense sweep.
pub const MIN_RAMP_SAMPLES: usize = 16;
/// Level values (light relative to the primary's maximum) at and above which the
/// fit's residuals are summarised: below, a sample is mostly the black's noise.
pub const RESIDUAL_FLOOR_REL: f64 = 0.1;

/// One uniform patch: what the projector was driven with and what the camera measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchMeasurement {
    /// Drive per projector primary (R, G, B), each in `[0, 1]`.
    pub drive_rgb: [f64; 3],
    /// Camera linear RGB of the patch, dark signal removed: counts per second of a pixel
    /// with `V = 1`, divided by the patch's screen flat field `G` (so `M` is at `G = 1`).
    pub counts_per_sec_rgb: [f64; 3],
    /// Variance of that mean per channel, (counts/s)²; all zero when unknown (every
    /// patch then weighs the same).
    pub variance_rgb: [f64; 3],
}

/// Everything a colour calibration shows the camera.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourSweep {
    /// Black frames (every primary at drive 0), averaged: `L_black`.
    pub black: PatchMeasurement,
    /// Per primary (R, G, B): that primary alone at many drives (the others at 0), one
    /// of them at full drive. Every `k/255` gives the table without interpolation.
    pub ramps: [Vec<PatchMeasurement>; 3],
    /// Mixtures of primaries (any drives): they pin `M` and show whether the primaries
    /// add (a DLP with a white segment does not).
    pub mixes: Vec<PatchMeasurement>,
}

/// How well the model explains its own measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourResiduals {
    /// RMS over ramp samples at level ≥ `RESIDUAL_FLOOR_REL` of (sample − monotone fit) /
    /// fit: the measurement noise the fit smoothed away.
    pub response_rms_rel: f64,
    /// Largest |M ĝ(v) − (y − L_black)| / |y − L_black| over every patch with light above
    /// the floor: non-additive primaries or a wrong `M` show here.
    pub mixing_max_rel: f64,
    pub mixing_rms_rel: f64,
    /// Samples the monotone fit pooled with a neighbour (noise below the next drive's).
    pub pooled_samples: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ColourFit {
    pub response: ProjectorResponse,
    pub mixing: Mixing,
    /// `L_black` at `G = 1`, counts/s (a noisy measurement of a near-zero black is held
    /// at 0: there is no negative light).
    pub black_counts_per_sec_rgb: [f64; 3],
    /// The seed's per-channel quadratic over the same samples, for comparison.
    pub quadratic: SeedQuadratic,
    pub residuals: ColourResiduals,
}

impl ColourFit {
    /// The black light as one value for the whole screen (what it is at `G = 1`).
    pub fn black_level_uniform(&self) -> BlackLevel {
        BlackLevel { format_version: BLACK_LEVEL_FORMAT_VERSION, uniform_counts_per_sec_rgb: Some(self.black_counts_per_sec_rgb), map: None }
    }

    /// The black light per projector pixel, `G(p) · L_black`: the form the twin's truth
    /// has, since the black light falls on the screen like any other (`G` from the
    /// screen's flat-field calibration).
    pub fn black_level_map(&self, screen_flat_field: &vilcap_scene::calibration::FlatField) -> Result<BlackLevel, CalibrateError> {
        let map = &screen_flat_field.map;
        let gain = map.image.channels.first().map(|(_, g)| g).ok_or_else(|| CalibrateError::invalid("screen_flat_field", "has no channel"))?;
        let channels = (0..3).map(|c| (["R", "G", "B"][c].to_string(), gain.iter().map(|g| (f64::from(*g) * self.black_counts_per_sec_rgb[c]) as f32).collect())).collect();
        let map = vilcap_scene::calibration::SidecarMap::new(map.width_px, map.height_px, channels);
        Ok(BlackLevel { format_version: BLACK_LEVEL_FORMAT_VERSION, uniform_counts_per_sec_rgb: None, map: Some(map) })
    }
}

fn check_patch(what: &str, p: &PatchMeasurement) -> Result<(), CalibrateError> {
    if !p.drive_rgb.iter().all(|d| (0.0..=1.0).contains(d)) {
        return Err(CalibrateError::invalid(format!("{what}.drive_rgb"), format!("{:?}: drives are in [0, 1]", p.drive_rgb)));
    }
    if !p.counts_per_sec_rgb.iter().all(|v| v.is_finite()) {
        return Err(CalibrateError::invalid(format!("{what}.counts_per_sec_rgb"), format!("{:?}: not finite", p.counts_per_sec_rgb)));
    }
    if !p.variance_rgb.iter().all(|v| v.is_finite() && *v >= 0.0) {
        return Err(CalibrateError::invalid(format!("{what}.variance_rgb"), format!("{:?}: variances are finite and not negative", p.variance_rgb)));
    }
    Ok(())
}

/// `g`, `M`, `L_black` and the seed's quadratic from a sweep (module doc). Refuses a
/// malformed sweep naming the patch, a ramp too short or without full drive, and a
/// primary that shows nothing above black.
pub fn fit_projector_colour(sweep: &ColourSweep) -> Result<ColourFit, CalibrateError> {
    check_patch("black", &sweep.black)?;
    if sweep.black.drive_rgb != [0.0; 3] {
        return Err(CalibrateError::invalid("black.drive_rgb", "black frames drive every primary at 0"));
    }
    for (c, ramp) in sweep.ramps.iter().enumerate() {
        for (i, p) in ramp.iter().enumerate() {
            let what = format!("ramps[{c}][{i}]");
            check_patch(&what, p)?;
            if (0..3).any(|o| o != c && p.drive_rgb[o] != 0.0) {
                return Err(CalibrateError::invalid(format!("{what}.drive_rgb"), format!("{:?}: a ramp drives its own primary only", p.drive_rgb)));
            }
        }
    }
    for (i, p) in sweep.mixes.iter().enumerate() {
        check_patch(&format!("mixes[{i}]"), p)?;
    }
    let black = sweep.black.counts_per_sec_rgb;
    let mut responses = Vec::with_capacity(3);
    let mut samples = Vec::with_capacity(3);
    for c in 0..3 {
        let fit = response::fit_primary(c, &sweep.ramps[c], &sweep.black)?;
        responses.push(fit.table.clone());
        samples.push(fit);
    }
    let table = |c: usize| responses[c].clone();
    let response = ProjectorResponse { format_version: vilcap_scene::calibration::PROJECTOR_RESPONSE_FORMAT_VERSION, red_rel: table(0), green_rel: table(1), blue_rel: table(2) };
    response.validate().map_err(|f| CalibrateError::Unphysical { quantity: "projector response", reason: f.to_string() })?;
    let quadratic = SeedQuadratic::fit(&samples)?;
    let patches: Vec<&PatchMeasurement> = sweep.ramps.iter().flatten().chain(&sweep.mixes).collect();
    let (mixing, mixing_max_rel, mixing_rms_rel) = mixing::fit_mixing(&response, &patches, &sweep.black)?;
    let (mut sum2, mut n, mut pooled) = (0.0, 0usize, 0usize);
    for s in &samples {
        pooled += s.pooled;
        for (raw, fitted) in s.raw.iter().zip(&s.fitted) {
            if *fitted >= RESIDUAL_FLOOR_REL {
                sum2 += ((raw.1 - fitted) / fitted).powi(2);
                n += 1;
            }
        }
    }
    let response_rms_rel = if n > 0 { (sum2 / n as f64).sqrt() } else { 0.0 };
    Ok(ColourFit {
        response,
        mixing,
        black_counts_per_sec_rgb: black.map(|v| v.max(0.0)),
        quadratic,
        residuals: ColourResiduals { response_rms_rel, mixing_max_rel, mixing_rms_rel, pooled_samples: pooled },
    })
}
