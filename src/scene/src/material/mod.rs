//! The object's BRDF, exactly (brdf.rs has the formula): Lambertian albedo coupled to a
//! GGX / Trowbridge–Reitz lobe with height-correlated Smith masking and Schlick Fresnel,
//! so that directional albedo never exceeds 1. ggx.rs: the microfacet functions;
//! spec_table.rs: the lobe's tabulated directional albedo; vndf.rs: visible-normal
//! sampling for the quadratures; albedo.rs: directional albedo by quadrature;
//! spatial.rs: UV → material.

pub mod albedo;
pub mod brdf;
pub mod error;
pub mod ggx;
pub mod spatial;
pub mod spec_table;
pub mod vndf;
mod vec3;

#[cfg(test)]
mod tests;

pub use albedo::{directional_albedo, AlbedoEstimate};
pub use brdf::{Material, MaterialSpec};
pub use error::{MaterialError, MaterialResult};
pub use ggx::{
    alpha_from_perceptual_roughness, ggx_d, ggx_lambda, schlick_fresnel, schlick_fresnel_rgb,
    smith_g1, smith_g2,
};
pub use spatial::{SmoothTextureMaterial, SpatialMaterial};
