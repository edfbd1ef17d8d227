//! The `[multiplex]` table checked: the probe's frames multiplexed over a grid of
//! projector regions. The plan holds `frames` frame slots per pose (black frames among
//! them); at each pose the engine predicts every (region, level) pair's light from the
//! calibration and the composed probe, chooses the design with the lowest predicted
//! `var(H)` among every kind at that budget (`vilcap_multiplex::choose_design`) or
//! takes the named one, and shows its frames in the slots with their exposures and
//! weights (engine/session/pose_patterns.rs).

use super::fault::Faults;
use super::sequence::SequenceFile;
use super::types::{Pattern, PlanMultiplex};
use vilcap_multiplex::DesignKind;
use vilcap_scene::{CameraSpec, InputError, InputErrorKind, LoadedRig};

/// Regions × levels are the unknowns every frame's prediction solves for.
const MAX_REGIONS: u32 = 64;
const MAX_FRAMES: usize = 512;
const DEFAULT_MIN_BLACK_FRAMES: usize = 2;
const DEFAULT_REFERENCE_ALBEDO: f64 = 0.5;
/// `design = "chosen"`: the chooser decides per pose.
pub const CHOSEN: &str = "chosen";

/// The checked table and its frame slots (the plan's patterns), or `None` without one.
pub fn check_multiplex(file: &SequenceFile, cameras: &[(usize, &CameraSpec)], rig: &LoadedRig, faults: Faults) -> Result<Option<(PlanMultiplex, Vec<Pattern>)>, InputError> {
    use InputErrorKind::*;
    let Some(m) = &file.multiplex else { return Ok(None) };
    let fault = |kind, key: &str, reason: String| faults.whole(kind, reason).field(format!("multiplex.{key}"));
    let Some(probe) = &file.probe else {
        return Err(fault(Contradiction, "regions", "[multiplex] multiplexes the probe's frames, but the sequence has no [probe]".into()));
    };
    if !file.patterns.is_empty() {
        return Err(faults
            .whole(Contradiction, "with [multiplex] a pose's frames are its design's: leave out [[patterns]]")
            .field("patterns"));
    }
    let [columns, rows] = m.regions;
    let (w, h) = (rig.rig.projector.width_px, rig.rig.projector.height_px);
    if columns == 0 || rows == 0 || columns * rows > MAX_REGIONS || columns > w || rows > h {
        return Err(fault(InvalidValue, "regions", format!("{columns} × {rows}: at least one region a side, at most {MAX_REGIONS} in all, on a {w} × {h} projector")));
    }
    let min_black_frames = m.min_black_frames.unwrap_or(DEFAULT_MIN_BLACK_FRAMES);
    if min_black_frames == 0 {
        return Err(fault(InvalidValue, "min_black_frames", "at least one black frame: it measures the black light every frame carries".into()));
    }
    let levels = (probe.levels[1] - probe.levels[0] + 1).max(1) as usize;
    if !(min_black_frames + 1..=MAX_FRAMES).contains(&m.frames) {
        return Err(fault(InvalidValue, "frames", format!("{}: more than min_black_frames ({min_black_frames}) and at most {MAX_FRAMES}", m.frames)));
    }
    if m.frames < levels + min_black_frames {
        return Err(fault(
            Contradiction,
            "frames",
            format!("{} frames cannot show {levels} levels plus {min_black_frames} black frames (every design lights each level at least once)", m.frames),
        ));
    }
    let design = match m.design.as_deref() {
        None | Some(CHOSEN) => None,
        Some(slug) => match DesignKind::from_slug(slug) {
            Some(kind) => Some(kind.slug().to_string()),
            None => {
                let kinds: Vec<String> = DesignKind::ALL.iter().map(|k| k.slug().replace('_', "-")).collect();
                return Err(fault(InvalidValue, "design", format!("`{slug}`: `{CHOSEN}` or one of {}", kinds.join(", "))));
            }
        },
    };
    let reference_albedo = m.reference_albedo.unwrap_or(DEFAULT_REFERENCE_ALBEDO);
    if !(reference_albedo > 0.0 && reference_albedo <= 1.0) {
        return Err(fault(InvalidValue, "reference_albedo", format!("{reference_albedo}: an albedo in (0, 1]")));
    }
    let name = &rig.rig.name;
    for &(c, cam) in cameras {
        if !(m.exposure_secs >= cam.exposure_min_secs && m.exposure_secs <= cam.exposure_max_secs) {
            let reason = format!("{} s is outside camera `{}`'s range [{}, {}] s (cameras[{c}] of rig `{name}`)", m.exposure_secs, cam.name, cam.exposure_min_secs, cam.exposure_max_secs);
            return Err(fault(Limit, "exposure_secs", reason));
        }
        if !(m.gain_db >= cam.gain_min_db && m.gain_db <= cam.gain_max_db) {
            let reason = format!("{} dB is outside camera `{}`'s range [{}, {}] dB (cameras[{c}] of rig `{name}`)", m.gain_db, cam.name, cam.gain_min_db, cam.gain_max_db);
            return Err(fault(Limit, "gain_db", reason));
        }
        if m.exposure_secs + cam.readout_secs >= file.grab_timeout_secs {
            let reason = format!("{} s exposure plus camera `{}`'s {} s readout is not below grab_timeout_secs {} s", m.exposure_secs, cam.name, cam.readout_secs, file.grab_timeout_secs);
            return Err(fault(Contradiction, "exposure_secs", reason));
        }
    }
    let plan = PlanMultiplex { columns, rows, frames: m.frames, min_black_frames, exposure_secs: m.exposure_secs, gain_db: m.gain_db, design, reference_albedo };
    let slots = (0..m.frames)
        .map(|k| Pattern {
            name: format!("multiplex frame {k}"),
            drive_rgb: [0.0; 3],
            image_file: None,
            exposure_secs: m.exposure_secs,
            gain_db: m.gain_db,
            weight: 0.0,
            probe_level: None,
            multiplex_frame: Some(k),
        })
        .collect();
    Ok(Some((plan, slots)))
}
