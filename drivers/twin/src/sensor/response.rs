//! The response `f`: linear counts `e / K_eff` to output counts before the pedestal.
//! Identity for a machine-vision camera; a power law or a table for a still camera.
//! The twin applies it exactly; `to_calibration` writes it in the calibration's type,
//! which is exact for Identity and Table and a fine table for Gamma.

use super::error::SensorError;
use vilcap_scene::calibration::{CameraResponse, ResponseModel, RESPONSE_FORMAT_VERSION};

/// Entries of the table that stands for a power law in the calibration (odd, so the
/// table is symmetric about zero; see `to_calibration`).
const GAMMA_TABLE_ENTRIES: usize = 4097;

#[derive(Debug, Clone, PartialEq)]
pub enum Response {
    Identity,
    /// `f(x) = S · sign(x) · (|x| / S)^(1/γ)` with `S` the full-scale linear counts
    /// (`2^bits − 1 − pedestal`): display gamma γ (2.2 for a still camera), so full scale
    /// maps to full scale. Odd about zero so that negative read-noise excursions stay
    /// invertible rather than being folded onto zero.
    Gamma(f64),
    /// Piecewise linear through `(linear_counts, response_counts)`, both strictly
    /// increasing; outside the table it holds the end values (the sensor clips), as
    /// `CameraResponse` does.
    Table { linear_counts: Vec<f64>, response_counts: Vec<f64> },
}

/// A response ready to evaluate per photosite: the table is built once, not per pixel.
pub(crate) enum Curve {
    Identity,
    Gamma { inv_gamma: f64, full_scale_counts: f64 },
    Table(CameraResponse),
}

impl Curve {
    pub(crate) fn forward(&self, linear_counts: f64) -> f64 {
        match self {
            Curve::Identity => linear_counts,
            Curve::Gamma { inv_gamma, full_scale_counts: s } => {
                linear_counts.signum() * s * (linear_counts.abs() / s).powf(*inv_gamma)
            }
            Curve::Table(t) => t.forward(linear_counts),
        }
    }
}

impl Response {
    pub fn validate(&self) -> Result<(), SensorError> {
        match self {
            Response::Identity => Ok(()),
            Response::Gamma(g) if g.is_finite() && *g > 0.0 => Ok(()),
            Response::Gamma(g) => Err(SensorError::Parameter { field: "response", value: *g, reason: "gamma must be positive and finite".into() }),
            Response::Table { .. } => self.as_table().map(drop),
        }
    }

    /// The curve to evaluate, for a sensor whose full-scale linear counts are
    /// `full_scale_counts` (only Gamma uses it).
    pub(crate) fn curve(&self, full_scale_counts: f64) -> Result<Curve, SensorError> {
        self.validate()?;
        if !(full_scale_counts.is_finite() && full_scale_counts > 0.0) {
            return Err(SensorError::Parameter {
                field: "pedestal_counts",
                value: full_scale_counts,
                reason: "leaves no range above the pedestal for the response".into(),
            });
        }
        Ok(match self {
            Response::Identity => Curve::Identity,
            Response::Gamma(g) => Curve::Gamma { inv_gamma: 1.0 / g, full_scale_counts },
            Response::Table { .. } => Curve::Table(self.as_table()?),
        })
    }

    /// The response in the calibration's own type (the twin's truth). A power law has
    /// no exact table: it is sampled at output-uniform steps over `[−S, S]`, so the
    /// inverse's error is at most a fraction of one output step (`S / 2048`) and the
    /// steep part near zero gets the dense linear samples it needs.
    pub fn to_calibration(&self, full_scale_counts: f64) -> Result<CameraResponse, SensorError> {
        match self.curve(full_scale_counts)? {
            Curve::Identity => Ok(CameraResponse::identity()),
            Curve::Table(t) => Ok(t),
            Curve::Gamma { inv_gamma, full_scale_counts: s } => {
                let half = (GAMMA_TABLE_ENTRIES / 2) as f64;
                let (mut linear, mut response) = (Vec::new(), Vec::new());
                for i in 0..GAMMA_TABLE_ENTRIES {
                    let t = (i as f64 - half) / half; // output fraction in [−1, 1]
                    response.push(s * t);
                    linear.push(t.signum() * s * t.abs().powf(1.0 / inv_gamma));
                }
                Ok(table(linear, response))
            }
        }
    }

    fn as_table(&self) -> Result<CameraResponse, SensorError> {
        let Response::Table { linear_counts, response_counts } = self else {
            return Err(SensorError::Response("not a table".into()));
        };
        let t = table(linear_counts.clone(), response_counts.clone());
        t.validate().map_err(|f| SensorError::Response(f.to_string()))?;
        Ok(t)
    }
}

fn table(linear_counts: Vec<f64>, response_counts: Vec<f64>) -> CameraResponse {
    CameraResponse { format_version: RESPONSE_FORMAT_VERSION, model: ResponseModel::Table, linear_counts, response_counts }
}
