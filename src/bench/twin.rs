//! The digital twin's figures that exist so far: the sensor's noise model on raw
//! photosites, the furnace test of the ground-truth renderer, and the materials'
//! directional albedo. The near-field rig figures join them with the rig renderer.

use crate::bench::figure::{Bound, Figure, Kind};

/// Photosites per signal level (the issue asks for at least 10⁵).
pub const NOISE_SAMPLES_PER_LEVEL: usize = 100_000;
/// Furnace image size: enough object pixels to see the worst texel.
pub const FURNACE_SIZE_PX: u32 = 48;

pub fn figures(accuracy: bool, _timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if accuracy {
        let noise = vilcap_twin::sensor::noise_variance_check(NOISE_SAMPLES_PER_LEVEL, 2024);
        if let Some(why) = &noise.failure {
            return Err(format!("noise check could not run: {why}"));
        }
        out.push(Figure::new("noise_variance_rel_error", noise.max_rel_error, "ratio", Bound::AtMost(0.03), Kind::Accuracy));
        let furnace = vilcap_twin::ground_truth::furnace_check(FURNACE_SIZE_PX).map_err(|e| e.to_string())?;
        out.push(Figure::new("furnace_rel_error", furnace.max_rel_error, "ratio", Bound::AtMost(0.003), Kind::Accuracy));
        let (max_albedo, quadrature_error) = vilcap_twin::ground_truth::max_albedo_check();
        out.push(Figure::new("max_albedo", max_albedo, "ratio", Bound::AtMost(1.0 + 1e-3), Kind::Accuracy));
        out.push(Figure::new("max_albedo_quadrature_error", quadrature_error, "ratio", Bound::Reported, Kind::Accuracy));
    }
    Ok(out)
}
