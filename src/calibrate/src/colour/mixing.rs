//! `M` by weighted least squares: every patch (ramps and mixtures) says
//! `y − L_black = M ĝ(v)` with `ĝ` the fitted response, one row of `M` per camera
//! channel; what is left over is the additivity residual. `C_{cam←probe}` the same way
//! from reference colours whose probe-space values are known.

use super::{PatchMeasurement, RESIDUAL_FLOOR_REL};
use crate::error::CalibrateError;
use nalgebra::{Matrix3, Vector3};
use vilcap_scene::calibration::{Channel, ColourTransform, Mixing, ProjectorResponse, COLOUR_FORMAT_VERSION, MIXING_FORMAT_VERSION};

const CHANNELS: [Channel; 3] = [Channel::Red, Channel::Green, Channel::Blue];

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Rows `r` of `A` from `Σ_i w_ir x_i x_iᵀ a_r = Σ_i w_ir y_ir x_i`.
fn weighted_rows(xs: &[[f64; 3]], ys: &[[f64; 3]], ws: &[[f64; 3]]) -> Option<[[f64; 3]; 3]> {
    let mut out = [[0.0; 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        let mut ata = Matrix3::<f64>::zeros();
        let mut atb = Vector3::<f64>::zeros();
        for ((x, y), w) in xs.iter().zip(ys).zip(ws) {
            let x = Vector3::from(*x);
            ata += x * x.transpose() * w[r];
            atb += x * (y[r] * w[r]);
        }
        let a = ata.lu().solve(&atb)?;
        if !a.iter().all(|v| v.is_finite()) {
            return None;
        }
        *row = [a.x, a.y, a.z];
    }
    Some(out)
}

/// `M`, and the largest and RMS relative residual over the patches with light above the floor.
pub(crate) fn fit_mixing(response: &ProjectorResponse, patches: &[&PatchMeasurement], black: &PatchMeasurement) -> Result<(Mixing, f64, f64), CalibrateError> {
    let b = black.counts_per_sec_rgb;
    let xs: Vec<[f64; 3]> = patches.iter().map(|p| [0, 1, 2].map(|c| response.forward(CHANNELS[c], p.drive_rgb[c]))).collect();
    let ys: Vec<[f64; 3]> = patches.iter().map(|p| [0, 1, 2].map(|r| p.counts_per_sec_rgb[r] - b[r])).collect();
    let known = patches.iter().any(|p| p.variance_rgb.iter().any(|v| *v > 0.0));
    let floor = patches.iter().flat_map(|p| p.variance_rgb).filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min);
    let ws: Vec<[f64; 3]> = patches
        .iter()
        .map(|p| {
            [0, 1, 2].map(|r| {
                let var = p.variance_rgb[r] + black.variance_rgb[r];
                if !known { 1.0 } else if var > 0.0 { 1.0 / var } else { 1.0 / floor }
            })
        })
        .collect();
    let m = weighted_rows(&xs, &ys, &ws).ok_or_else(|| CalibrateError::Unphysical {
        quantity: "mixing",
        reason: "the patches do not determine M: every primary needs light of its own (ramps at full drive)".into(),
    })?;
    let mixing = Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: m };
    mixing.validate().map_err(|f| CalibrateError::Unphysical { quantity: "mixing", reason: f.to_string() })?;
    let (mut max_rel, mut sum2, mut n) = (0.0f64, 0.0, 0usize);
    for (x, y) in xs.iter().zip(&ys) {
        if x.iter().copied().fold(0.0, f64::max) < RESIDUAL_FLOOR_REL {
            continue;
        }
        let predicted = [0, 1, 2].map(|r| m[r][0] * x[0] + m[r][1] * x[1] + m[r][2] * x[2]);
        let rel = norm([0, 1, 2].map(|r| predicted[r] - y[r])) / norm(*y).max(f64::MIN_POSITIVE);
        max_rel = max_rel.max(rel);
        sum2 += rel * rel;
        n += 1;
    }
    Ok((mixing, max_rel, if n > 0 { (sum2 / n as f64).sqrt() } else { 0.0 }))
}

/// `C_{cam←probe}` and how well it explains its colours.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeTransformFit {
    pub transform: ColourTransform,
    /// RMS and largest of |C p − y| / |y| over the reference colours.
    pub rms_rel: f64,
    pub max_rel: f64,
}

/// `C` by least squares from reference colours: `probe_rgb[i]` the colour's value in the
/// probe's space (a chart's known linear values), `camera_rgb[i]` what the camera
/// measured of it (linear, any common scale: the region scales absorb it). Needs three
/// colours that span RGB; a near-singular result is refused, since the compositor
/// inverts it.
pub fn fit_camera_from_probe(probe_rgb: &[[f64; 3]], camera_rgb: &[[f64; 3]]) -> Result<ProbeTransformFit, CalibrateError> {
    if probe_rgb.len() != camera_rgb.len() {
        return Err(CalibrateError::invalid("camera_rgb", format!("{} measured colours for {} reference colours", camera_rgb.len(), probe_rgb.len())));
    }
    if probe_rgb.len() < 3 {
        return Err(CalibrateError::TooFewSamples { input: "reference colours".into(), found: probe_rgb.len(), need: 3 });
    }
    for (what, set) in [("probe_rgb", probe_rgb), ("camera_rgb", camera_rgb)] {
        if let Some(i) = set.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(CalibrateError::invalid(format!("{what}[{i}]"), format!("{:?}: not finite", set[i])));
        }
    }
    let ones = vec![[1.0; 3]; probe_rgb.len()];
    let c = weighted_rows(probe_rgb, camera_rgb, &ones).ok_or_else(|| CalibrateError::Unphysical {
        quantity: "camera_from_probe",
        reason: "the reference colours do not span RGB (need three independent colours)".into(),
    })?;
    let transform = ColourTransform { format_version: COLOUR_FORMAT_VERSION, camera_from_probe: c };
    transform.validate().map_err(|f| CalibrateError::Unphysical { quantity: "camera_from_probe", reason: f.to_string() })?;
    let (mut max_rel, mut sum2) = (0.0f64, 0.0);
    for (p, y) in probe_rgb.iter().zip(camera_rgb) {
        let predicted = [0, 1, 2].map(|r| c[r][0] * p[0] + c[r][1] * p[1] + c[r][2] * p[2]);
        let rel = norm([0, 1, 2].map(|r| predicted[r] - y[r])) / norm(*y).max(f64::MIN_POSITIVE);
        max_rel = max_rel.max(rel);
        sum2 += rel * rel;
    }
    Ok(ProbeTransformFit { transform, rms_rel: (sum2 / probe_rgb.len() as f64).sqrt(), max_rel })
}
