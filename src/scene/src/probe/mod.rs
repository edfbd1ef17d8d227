//! Lat-long HDR light probes: the one direction ↔ texel convention (convention.rs),
//! `R_env` from board to probe frame (env_rotation.rs; in degrees: rotation_deg.rs),
//! the probe itself with lookups and integrals (latlong.rs), bad-texel reports
//! (texel_check.rs), EXR files (exr_io.rs) and analytic probes with exact integrals
//! (analytic.rs).
//!
//! Probe files of other formats and layouts all become the one [`LatLongProbe`]:
//! Radiance HDR (radiance_io.rs), PFM (pfm_io.rs) and EXR of any shape (exr_image.rs)
//! are read into an [`HdrImage`]; a [`ProbeLayout`] (layout.rs: lat-long, Debevec's
//! angular map, cube crosses) maps it to directions and resample.rs resamples it,
//! keeping its integral; [`load_probe`] (load.rs) does all of it and sanitizes. The
//! built-in default probe is a procedural sky with an exact sun (sky.rs,
//! cap_overlap.rs). [`PrefilteredProbe`] (prefilter.rs, mip_chain.rs) averages a probe
//! over a solid angle exactly as a GPU trilinear sampler does. docs/probes.md states
//! every mapping.

pub mod analytic;
mod angular_map;
mod cap_overlap;
pub mod convention;
mod cube_cross;
mod debevec_frame;
pub mod env_rotation;
pub mod error;
pub mod exr_image;
pub mod exr_io;
mod file_bytes;
pub mod file_error;
pub mod hdr_image;
pub mod latlong;
pub mod layout;
pub mod load;
pub mod mip_chain;
pub mod pfm_io;
pub mod prefilter;
pub mod radiance_io;
mod resample;
mod rotation_deg;
pub mod sky;
pub mod texel_check;

#[cfg(test)]
mod layout_tests;
#[cfg(test)]
mod tests;

pub use analytic::{AnalyticProbe, CosineProbe, UniformProbe};
pub use convention::{
    direction_from_uv, texel_centre_uv, texel_direction, texel_solid_angle_sr, uv_from_direction,
};
pub use env_rotation::EnvRotation;
pub use error::{ProbeError, ProbeResult};
pub use exr_image::read_exr_image;
pub use exr_io::{read_probe_exr, read_probe_exr_sanitized, write_probe_exr, ExrPrecision};
pub use file_error::{PfmProblem, ProbeFileError, ProbeFileResult};
pub use hdr_image::HdrImage;
pub use latlong::LatLongProbe;
pub use layout::ProbeLayout;
pub use load::{load_probe, read_probe_image, ProbeFormat};
pub use mip_chain::MipLevel;
pub use pfm_io::{read_pfm, write_pfm};
pub use prefilter::PrefilteredProbe;
pub use radiance_io::{read_radiance_hdr, write_radiance_hdr, RGBE_MAX};
pub use sky::{default_sky_probe, ProceduralSky, SkyParameters};
pub use texel_check::{TexelPosition, TexelReport};
