//! Lat-long HDR light probes: the one direction ↔ texel convention (convention.rs),
//! `R_env` from board to probe frame (env_rotation.rs), the probe itself with lookups
//! and integrals (latlong.rs), bad-texel reports (texel_check.rs), EXR files
//! (exr_io.rs) and analytic probes with exact integrals (analytic.rs).

pub mod analytic;
pub mod convention;
pub mod env_rotation;
pub mod error;
pub mod exr_io;
pub mod latlong;
pub mod texel_check;

#[cfg(test)]
mod tests;

pub use analytic::{AnalyticProbe, CosineProbe, UniformProbe};
pub use convention::{
    direction_from_uv, texel_centre_uv, texel_direction, texel_solid_angle_sr, uv_from_direction,
};
pub use env_rotation::EnvRotation;
pub use error::{ProbeError, ProbeResult};
pub use exr_io::{read_probe_exr, read_probe_exr_sanitized, write_probe_exr, ExrPrecision};
pub use latlong::LatLongProbe;
pub use texel_check::{TexelPosition, TexelReport};
