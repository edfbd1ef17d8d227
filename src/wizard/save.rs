//! Saving what the wizard accepted: the rig's current calibration with the accepted
//! steps' tables written over it, a new provenance (this session's inputs and residuals,
//! and what was kept from before), the set saved in the rig's folder under the name the
//! rig file gives, the previous calibration file kept beside it under its hash, and the
//! rig file pointed at the new hash. The rig is loaded again at the end, as a run would
//! load it: a calibration the rig would refuse is an error here, not at the next run.

use super::step::StepId;
use super::WizardError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vilcap_scene::calibration::{CalibrationSet, CalibrationSource, Provenance, SavedCalibration};
use vilcap_scene::hash::ContentHash;
use vilcap_scene::LoadedRig;

/// One accepted step, as the provenance records it.
pub struct AcceptedStep {
    pub step: StepId,
    pub attempt: u32,
    pub inputs: Vec<String>,
    pub residuals: BTreeMap<String, f64>,
}

/// What was saved, and where.
#[derive(Debug)]
pub struct SavedWizard {
    pub saved: SavedCalibration,
    pub rig_file: PathBuf,
    /// The calibration file the rig named before, kept under its hash (`None` when
    /// there was none to keep).
    pub previous: Option<PathBuf>,
}

/// The set the rig names now (empty when it is the placeholder or cannot be read: a
/// broken calibration is what the wizard replaces).
pub fn starting_set(rig: &LoadedRig) -> (CalibrationSet, Option<String>) {
    match rig.load_calibration() {
        Ok(Some(set)) if set.provenance.is_some() => (set, None),
        Ok(_) => (empty_set(rig), None),
        Err(e) => (empty_set(rig), Some(format!("the rig's calibration cannot be used ({e}); starting from an empty one"))),
    }
}

fn empty_set(rig: &LoadedRig) -> CalibrationSet {
    CalibrationSet::new(&rig.rig.name, provenance(vec![], BTreeMap::new()))
}

fn provenance(inputs: Vec<String>, residuals: BTreeMap<String, f64>) -> Provenance {
    // `utc_now_string` has milliseconds: RFC 3339 allows the fraction.
    Provenance { created_utc: crate::records::utc_now_string(), software_version: format!("vilcap {}", env!("CARGO_PKG_VERSION")), source: CalibrationSource::Measured, inputs, residuals }
}

/// The new provenance: this session's steps, then what the previous set's provenance
/// said about steps not redone (by their name prefix).
pub fn merged_provenance(previous: Option<&Provenance>, accepted: &[AcceptedStep]) -> Provenance {
    let redone = |name: &str| accepted.iter().any(|a| name.starts_with(&format!("{}:", a.step.name())) || name.starts_with(&format!("{}.", a.step.name().replace('-', "_"))));
    let mut inputs = Vec::new();
    let mut residuals = BTreeMap::new();
    for a in accepted {
        inputs.extend(a.inputs.iter().map(|i| if i.starts_with(&format!("{}:", a.step.name())) { i.clone() } else { format!("{}: {i}", a.step.name()) }));
        if a.attempt > 0 {
            inputs.push(format!("{}: accepted on attempt {}", a.step.name(), a.attempt + 1));
        }
        for (k, v) in &a.residuals {
            residuals.insert(format!("{}.{k}", a.step.name().replace('-', "_")), *v);
        }
    }
    if let Some(p) = previous {
        inputs.extend(p.inputs.iter().filter(|i| !redone(i)).cloned());
        for (k, v) in &p.residuals {
            if !redone(k) && !residuals.contains_key(k) {
                residuals.insert(k.clone(), *v);
            }
        }
    }
    provenance(inputs, residuals)
}

/// Write `set` for `rig` (loaded from `rig_path`) and point the rig file at it.
pub fn save(rig: &LoadedRig, rig_path: &Path, set: &CalibrationSet) -> Result<SavedWizard, WizardError> {
    let folder = rig.folder.clone().ok_or_else(|| WizardError::Save("an embedded rig has no folder to save into; give a rig file".into()))?;
    set.check_matches_rig(&rig.rig).map_err(|f| WizardError::Save(format!("the calibration does not fit rig `{}`: {f}", rig.rig.name)))?;
    let old_path = folder.join(&rig.rig.calibration_file);
    // Keep what the rig named before, under its own hash (its sidecars are named by
    // theirs and stay where they are).
    let previous = match std::fs::read(&old_path) {
        Ok(bytes) => {
            let hash = ContentHash::of(&bytes);
            let hex = hash.0.trim_start_matches("sha256:");
            let stem = rig.rig.calibration_file.trim_end_matches(".toml");
            let kept = folder.join(format!("{stem}-{}.toml", &hex[..16]));
            write_file(&kept, &bytes).map_err(|e| WizardError::Save(format!("{}: {e}", kept.display())))?;
            Some(kept)
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(WizardError::Save(format!("{}: {e}", old_path.display()))),
    };
    let saved = set.save(&folder, &rig.rig.calibration_file).map_err(|e| WizardError::Save(e.to_string()))?;
    let text = point_rig_at(&rig.text, &rig.rig.calibration_sha256, &saved.content_hash).ok_or_else(|| {
        WizardError::Save(format!("{}: cannot find `calibration_sha256 = \"{}\"` to replace", rig_path.display(), rig.rig.calibration_sha256))
    })?;
    write_file(rig_path, text.as_bytes()).map_err(|e| WizardError::Save(format!("{}: {e}", rig_path.display())))?;
    // As the next run will load it.
    let reloaded = LoadedRig::load(rig_path).map_err(|e| WizardError::Save(format!("the rig refuses the saved calibration: {e}")))?;
    reloaded.load_calibration().map_err(|e| WizardError::Save(format!("the rig refuses the saved calibration: {e}")))?;
    Ok(SavedWizard { saved, rig_file: rig_path.to_path_buf(), previous })
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), crate::records::RecordsError> {
    crate::records::write_atomic(&crate::records::RealStorage, path, bytes)
}

/// The rig file's text with its `calibration_sha256` value replaced (only that key's
/// line; comments and layout kept). `None` if the key's line is not found.
pub fn point_rig_at(text: &str, old: &str, new: &ContentHash) -> Option<String> {
    let mut out = String::with_capacity(text.len());
    let mut done = false;
    for line in text.split_inclusive('\n') {
        let key = line.trim_start();
        if !done && key.starts_with("calibration_sha256") && line.contains(old) {
            out.push_str(&line.replacen(old, &new.0, 1));
            done = true;
        } else {
            out.push_str(line);
        }
    }
    done.then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_hash_line_changes() {
        let text = "# calibration_sha256 = \"sha256:aa\" in a comment\nname = \"r\"\ncalibration_sha256 = \"sha256:aa\" # pinned\n[x]\ny = 1\n";
        let new = ContentHash("sha256:bb".into());
        let out = point_rig_at(text, "sha256:aa", &new).unwrap();
        assert_eq!(out, "# calibration_sha256 = \"sha256:aa\" in a comment\nname = \"r\"\ncalibration_sha256 = \"sha256:bb\" # pinned\n[x]\ny = 1\n");
        assert!(point_rig_at("name = \"r\"\n", "sha256:aa", &new).is_none());
    }

    #[test]
    fn provenance_keeps_what_was_not_redone() {
        let mut old = provenance(vec!["intrinsics: 30 board views".into(), "dark: 6 exposures".into()], BTreeMap::new());
        old.residuals.insert("intrinsics.reprojection_rms_px".into(), 0.2);
        old.residuals.insert("dark.fit_rms_counts".into(), 0.01);
        let step = AcceptedStep { step: StepId::Dark, attempt: 1, inputs: vec!["7 exposures".into()], residuals: [("fit_rms_counts".to_string(), 0.02)].into() };
        let p = merged_provenance(Some(&old), &[step]);
        assert_eq!(p.inputs, vec!["dark: 7 exposures", "dark: accepted on attempt 2", "intrinsics: 30 board views"]);
        assert_eq!(p.residuals.get("dark.fit_rms_counts"), Some(&0.02));
        assert_eq!(p.residuals.get("intrinsics.reprojection_rms_px"), Some(&0.2));
        p.validate().unwrap();
    }
}
