//! The camera response `f`: linear counts `e / K` to output counts before the pedestal.
//! Identity for a machine-vision camera; a table for a still camera's curve. A table
//! must be strictly increasing in both columns so `f⁻¹` exists; between entries it is
//! linear, and outside the table it holds the end value (the sensor clips).

use super::error::{all_finite, check_version, Fault};
use serde::{Deserialize, Serialize};

pub const RESPONSE_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseModel {
    Identity,
    Table,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraResponse {
    pub format_version: u32,
    pub model: ResponseModel,
    /// Table only: `e / K` at each entry, strictly increasing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub linear_counts: Vec<f64>,
    /// Table only: `f(e / K)` at each entry, strictly increasing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub response_counts: Vec<f64>,
}

impl CameraResponse {
    pub fn identity() -> CameraResponse {
        CameraResponse { format_version: RESPONSE_FORMAT_VERSION, model: ResponseModel::Identity, linear_counts: vec![], response_counts: vec![] }
    }

    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, RESPONSE_FORMAT_VERSION, "camera response")?;
        match self.model {
            ResponseModel::Identity => {
                if !self.linear_counts.is_empty() || !self.response_counts.is_empty() {
                    return Err(Fault::invalid("model", "an identity response has no table; drop the columns or say `table`"));
                }
            }
            ResponseModel::Table => {
                if self.linear_counts.len() < 2 || self.linear_counts.len() != self.response_counts.len() {
                    return Err(Fault::invalid(
                        "response_counts",
                        format!("a table needs two equal columns of 2 or more; found {} and {}", self.linear_counts.len(), self.response_counts.len()),
                    ));
                }
                for (key, col) in [("linear_counts", &self.linear_counts), ("response_counts", &self.response_counts)] {
                    all_finite(key, col)?;
                    if let Some(i) = col.windows(2).position(|w| !(w[1] > w[0])) {
                        return Err(Fault::invalid(key, format!("not strictly increasing at entry {} ({} then {})", i + 1, col[i], col[i + 1])));
                    }
                }
            }
        }
        Ok(())
    }

    /// `f(linear)`.
    pub fn forward(&self, linear_counts: f64) -> f64 {
        match self.model {
            ResponseModel::Identity => linear_counts,
            ResponseModel::Table => interpolate(&self.linear_counts, &self.response_counts, linear_counts),
        }
    }

    /// `f⁻¹(z)`, `z` with the pedestal already taken off.
    pub fn inverse(&self, response_counts: f64) -> f64 {
        match self.model {
            ResponseModel::Identity => response_counts,
            ResponseModel::Table => interpolate(&self.response_counts, &self.linear_counts, response_counts),
        }
    }
}

/// Piecewise-linear `y(x)` through increasing `xs`, holding the end values outside.
pub fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return f64::NAN;
    }
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let i = xs[..n].partition_point(|v| *v <= x).clamp(1, n - 1);
    let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    ys[i - 1] + t * (ys[i] - ys[i - 1])
}
