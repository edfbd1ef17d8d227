//! Checks of a parsed sequence against itself and its rig, before anything moves:
//! top-level settings, pins, cameras and patterns. Segments are checked in `poses`.

use super::fault::Faults;
use super::sequence::{PatternEntry, SequenceFile, SEQUENCE_FORMAT_VERSION};
use super::source::is_plain_name;
use super::types::Pattern;
use std::path::Path;
use vilcap_scene::{CameraSpec, InputError, InputErrorKind, LoadedRig};

pub fn check_top(file: &SequenceFile, rig: &LoadedRig, faults: Faults) -> Result<(), InputError> {
    use InputErrorKind::*;
    if file.format_version != SEQUENCE_FORMAT_VERSION {
        let reason = format!("sequence format version {} is not supported (this build reads {SEQUENCE_FORMAT_VERSION})", file.format_version);
        return Err(faults.top(InvalidValue, "format_version", reason));
    }
    if !is_plain_name(&file.name) {
        return Err(faults.top(InvalidValue, "name", format!("name `{}` is not of [A-Za-z0-9._-]+", file.name)));
    }
    if file.rig != rig.rig.name {
        let reason = format!("sequence names rig `{}` but {} is rig `{}`", file.rig, rig.source, rig.rig.name);
        return Err(faults.top(Contradiction, "rig", reason));
    }
    if let Some(pin) = &file.rig_sha256 {
        if *pin != rig.rig_sha256.0 {
            return Err(faults.top(HashMismatch, "rig_sha256", format!("pinned {pin} but rig file {} hashes to {}", rig.source, rig.rig_sha256)));
        }
    }
    if let Some(pin) = &file.calibration_sha256 {
        let actual = rig.calibration_sha256();
        if *pin != actual.0 {
            return Err(faults.top(HashMismatch, "calibration_sha256", format!("pinned {pin} but rig `{}` uses calibration {actual}", rig.rig.name)));
        }
    }
    if !(file.settle_secs.is_finite() && file.settle_secs >= 0.0) {
        return Err(faults.top(InvalidValue, "settle_secs", format!("{} s must be zero or positive", file.settle_secs)));
    }
    if !(file.grab_timeout_secs.is_finite() && file.grab_timeout_secs > 0.0) {
        return Err(faults.top(InvalidValue, "grab_timeout_secs", format!("{} s must be positive", file.grab_timeout_secs)));
    }
    let pt = &rig.rig.pan_tilt;
    for (key, v, max, rig_key, unit) in [
        ("speed_deg_per_sec", file.speed_deg_per_sec, pt.max_speed_deg_per_sec, "max_speed_deg_per_sec", "°/s"),
        ("accel_deg_per_sec2", file.accel_deg_per_sec2, pt.max_accel_deg_per_sec2, "max_accel_deg_per_sec2", "°/s²"),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(faults.top(InvalidValue, key, format!("{v} {unit} must be positive")));
        }
        if v > max {
            let reason = format!("{v} {unit} is above the limit {max} {unit} (pan_tilt.{rig_key} of rig `{}`)", rig.rig.name);
            return Err(faults.top(Limit, key, reason));
        }
    }
    Ok(())
}

/// The cameras the plan uses, with their index in the rig file: the listed ones, or
/// every rig camera in rig order. An unknown name is an invalid value (the key is
/// there; its value names nothing).
pub fn check_cameras<'r>(file: &SequenceFile, rig: &'r LoadedRig, faults: Faults) -> Result<Vec<(usize, &'r CameraSpec)>, InputError> {
    let Some(names) = &file.cameras else { return Ok(rig.rig.cameras.iter().enumerate().collect()) };
    if names.is_empty() {
        return Err(faults.top(InputErrorKind::EmptyPlan, "cameras", "no cameras: the plan would capture nothing"));
    }
    let mut chosen: Vec<(usize, &CameraSpec)> = Vec::with_capacity(names.len());
    for name in names {
        if chosen.iter().any(|(_, c)| c.name == *name) {
            return Err(faults.top(InputErrorKind::Duplicate, "cameras", format!("camera `{name}` is listed twice")));
        }
        let Some(found) = rig.rig.cameras.iter().enumerate().find(|(_, c)| c.name == *name) else {
            let known = rig.rig.cameras.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ");
            return Err(faults.top(InputErrorKind::InvalidValue, "cameras", format!("camera `{name}` is not in rig `{}` (it has {known})", rig.rig.name)));
        };
        chosen.push(found);
    }
    Ok(chosen)
}

pub fn check_patterns(
    file: &SequenceFile,
    folder: Option<&Path>,
    cameras: &[(usize, &CameraSpec)],
    rig: &LoadedRig,
    faults: Faults,
) -> Result<Vec<Pattern>, InputError> {
    if file.patterns.is_empty() {
        return Err(faults.whole(InputErrorKind::EmptyPlan, "no [[patterns]]: the plan would capture nothing").field("patterns"));
    }
    let mut out: Vec<Pattern> = Vec::with_capacity(file.patterns.len());
    for (i, p) in file.patterns.iter().enumerate() {
        if let Some(first) = out.iter().position(|q| q.name == p.name) {
            let reason = format!("pattern name `{}` is already used by patterns[{first}]", p.name);
            return Err(faults.entry(InputErrorKind::Duplicate, "patterns", i, "name", reason));
        }
        out.push(check_pattern(file, p, i, folder, cameras, file.grab_timeout_secs, rig, faults)?);
    }
    Ok(out)
}

fn check_pattern(
    file: &SequenceFile,
    p: &PatternEntry,
    i: usize,
    folder: Option<&Path>,
    cameras: &[(usize, &CameraSpec)],
    grab_timeout_secs: f64,
    rig: &LoadedRig,
    faults: Faults,
) -> Result<Pattern, InputError> {
    use InputErrorKind::*;
    let fault = |kind, key: &str, reason: String| faults.entry(kind, "patterns", i, key, reason);
    if p.name.is_empty() {
        return Err(fault(InvalidValue, "name", "a pattern needs a non-empty name".into()));
    }
    if let Some(level) = p.probe_level {
        let Some(probe) = &file.probe else {
            return Err(fault(Contradiction, "probe_level", format!("pattern `{}` shows the probe, but the sequence has no [probe]", p.name)));
        };
        if p.drive.is_some() || p.image_file.is_some() {
            return Err(fault(Contradiction, "probe_level", format!("pattern `{}` shows the probe: it has no `drive` or `image_file`", p.name)));
        }
        let [lo, hi] = probe.levels;
        // Inverted levels are the [probe] table's own fault, reported there.
        if lo <= hi && !(lo..=hi).contains(&level) {
            return Err(fault(Limit, "probe_level", format!("level {level} is outside the probe's levels {lo} ..= {hi}")));
        }
    } else if p.drive.is_none() && p.image_file.is_none() {
        return Err(fault(Contradiction, "drive", format!("pattern `{}` has neither `drive` nor `image_file`: nothing to show", p.name)));
    }
    let drive = p.drive.unwrap_or([1.0; 3]);
    if let Some(bad) = drive.iter().find(|d| !(0.0..=1.0).contains(*d)) {
        return Err(fault(InvalidValue, "drive", format!("drive value {bad} is outside [0, 1]")));
    }
    if let Some(image) = &p.image_file {
        check_image(image, folder).map_err(|(kind, reason)| fault(kind, "image_file", reason))?;
    }
    let name = &rig.rig.name;
    for &(c, cam) in cameras {
        if !(p.exposure_secs >= cam.exposure_min_secs && p.exposure_secs <= cam.exposure_max_secs) {
            let reason = format!(
                "{} s is outside camera `{}`'s range [{}, {}] s (cameras[{c}].exposure_min_secs/exposure_max_secs of rig `{name}`)",
                p.exposure_secs, cam.name, cam.exposure_min_secs, cam.exposure_max_secs
            );
            return Err(fault(Limit, "exposure_secs", reason));
        }
        if !(p.gain_db >= cam.gain_min_db && p.gain_db <= cam.gain_max_db) {
            let reason = format!(
                "{} dB is outside camera `{}`'s range [{}, {}] dB (cameras[{c}].gain_min_db/gain_max_db of rig `{name}`)",
                p.gain_db, cam.name, cam.gain_min_db, cam.gain_max_db
            );
            return Err(fault(Limit, "gain_db", reason));
        }
        // A grab that always outlasts its timeout would fail every pose at run time.
        let grab_secs = p.exposure_secs + cam.readout_secs;
        if grab_secs >= grab_timeout_secs {
            let reason = format!(
                "{} s exposure plus camera `{}`'s {} s readout is not below grab_timeout_secs {grab_timeout_secs} s: every grab would time out",
                p.exposure_secs, cam.name, cam.readout_secs
            );
            return Err(fault(Contradiction, "exposure_secs", reason));
        }
    }
    if !p.weight.is_finite() {
        return Err(fault(InvalidValue, "weight", format!("weight {} is not finite", p.weight)));
    }
    Ok(Pattern {
        name: p.name.clone(),
        drive_rgb: drive.map(|d| d as f32),
        image_file: p.image_file.clone(),
        exposure_secs: p.exposure_secs,
        gain_db: p.gain_db,
        weight: p.weight,
        probe_level: p.probe_level,
        multiplex_frame: None,
    })
}

/// The image must exist beside the sequence and be a PNG we can read (header only).
fn check_image(image: &str, folder: Option<&Path>) -> Result<(), (InputErrorKind, String)> {
    let Some(folder) = folder else {
        return Err((InputErrorKind::MissingFile, format!("image file `{image}`: an embedded sequence has no folder to read it from")));
    };
    let path = folder.join(image);
    if !path.is_file() {
        return Err((InputErrorKind::MissingFile, format!("image file {} does not exist", path.display())));
    }
    image::image_dimensions(&path).map_err(|e| (InputErrorKind::InvalidValue, format!("image file {} is not a readable PNG: {e}", path.display())))?;
    Ok(())
}
