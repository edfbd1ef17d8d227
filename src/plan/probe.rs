//! The `[probe]` table checked: the probe's source exists, its levels make sense, and a
//! plan with probe patterns subtracts its black (the weights sum to zero, so the black
//! light and the dark signal cancel in `H`).

use super::fault::Faults;
use super::sequence::SequenceFile;
use super::types::{Pattern, PlanProbe};
use std::path::Path;
use vilcap_illumination::levels::LevelRange;
use vilcap_scene::{InputError, InputErrorKind};

/// The built-in procedural sky's name in `[probe].source`.
pub const SKY_SOURCE: &str = "sky";
const DEFAULT_LATLONG_WIDTH_PX: usize = 1024;
/// An object's centre lies on the board, not metres away from it.
const MAX_OBJECT_POINT_M: f64 = 2.0;

fn fault(faults: Faults, kind: InputErrorKind, key: &str, reason: String) -> InputError {
    faults.whole(kind, reason).field(format!("probe.{key}"))
}

/// `multiplexed`: the frames are `[multiplex]`'s slots, whose content and weights each
/// pose's design decides (its weights cancel the black by construction).
pub fn check_probe(file: &SequenceFile, folder: Option<&Path>, patterns: &[Pattern], multiplexed: bool, faults: Faults) -> Result<Option<PlanProbe>, InputError> {
    use InputErrorKind::*;
    let Some(probe) = &file.probe else { return Ok(None) };
    let [lo, hi] = probe.levels;
    LevelRange::new(lo, hi).map_err(|e| fault(faults, InvalidValue, "levels", e.to_string()))?;
    let scale = probe.scale.unwrap_or(1.0);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(fault(faults, InvalidValue, "scale", format!("scale {scale} must be positive and finite")));
    }
    let rotation_deg = probe.rotation_deg.unwrap_or([0.0; 3]);
    if rotation_deg.iter().any(|a| !a.is_finite()) {
        return Err(fault(faults, InvalidValue, "rotation_deg", "angles must be finite".into()));
    }
    let latlong_width_px = probe.latlong_width_px.unwrap_or(DEFAULT_LATLONG_WIDTH_PX);
    if !(8..=8192).contains(&latlong_width_px) || latlong_width_px % 2 != 0 {
        return Err(fault(faults, InvalidValue, "latlong_width_px", format!("{latlong_width_px}: an even width in 8 ..= 8192")));
    }
    if let Some(p) = probe.object_point_board_m {
        if !p.iter().all(|c| c.is_finite() && c.abs() <= MAX_OBJECT_POINT_M) {
            return Err(fault(faults, InvalidValue, "object_point_board_m", format!("{p:?}: metres on the board, finite and within {MAX_OBJECT_POINT_M} m of its origin")));
        }
    }
    let source = if probe.source == SKY_SOURCE {
        SKY_SOURCE.to_string()
    } else {
        let Some(folder) = folder else {
            return Err(fault(faults, MissingFile, "source", format!("probe file `{}`: an embedded sequence has no folder to read it from", probe.source)));
        };
        let path = folder.join(&probe.source);
        if !path.is_file() {
            return Err(fault(faults, MissingFile, "source", format!("probe file {} does not exist", path.display())));
        }
        path.canonicalize().unwrap_or(path).display().to_string()
    };
    if multiplexed {
        return Ok(Some(PlanProbe { source, rotation_deg, scale, level_min: lo, level_max: hi, latlong_width_px, object_point_board_m: probe.object_point_board_m }));
    }
    if !patterns.iter().any(|p| p.probe_level.is_some()) {
        return Err(fault(faults, Contradiction, "source", "a [probe] but no pattern with `probe_level`: the probe is never shown".into()));
    }
    // Black frames must cancel the lit frames' black light and dark signal.
    let sum: f64 = patterns.iter().map(|p| p.weight).sum();
    let size: f64 = patterns.iter().map(|p| p.weight.abs()).sum();
    if sum.abs() > 1e-9 * size {
        return Err(faults.whole(
            Contradiction,
            format!("the pattern weights sum to {sum}, not 0: with probe patterns the black frames' weights must cancel the lit ones' (Σw = 0), or the black light stays in H"),
        ).field("patterns"));
    }
    Ok(Some(PlanProbe { source, rotation_deg, scale, level_min: lo, level_max: hi, latlong_width_px, object_point_board_m: probe.object_point_board_m }))
}
