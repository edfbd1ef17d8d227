//! What the steps' tests share: the embedded twin rig, an empty measured set, a step's
//! context, and accepting an outcome as the wizard does (every check passing, residual
//! names with units, the tables applied and the set still valid).

use super::step::{StepContext, StepOutcome};
use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use std::collections::BTreeMap;
use vilcap_scene::calibration::{CalibrationSet, CalibrationSource, Provenance, RESIDUAL_UNITS};
use vilcap_scene::LoadedRig;

pub fn twin() -> LoadedRig {
    LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap()
}

pub fn provenance() -> Provenance {
    Provenance { created_utc: "2026-01-01T00:00:00Z".into(), software_version: "test".into(), source: CalibrationSource::Measured, inputs: vec![], residuals: BTreeMap::new() }
}

pub fn empty_set() -> CalibrationSet {
    CalibrationSet::new(TWIN_RIG_NAME, provenance())
}

/// Camera `cam0`, two threads.
pub fn ctx<'a>(rig: &'a LoadedRig, attempt: u32, seed: u64, params: &'a toml::Table, so_far: &'a CalibrationSet) -> StepContext<'a> {
    StepContext { rig, camera: "cam0", attempt, seed, params, so_far, threads: 2 }
}

/// Every check passes; the residuals carry a unit; the tables go into the set, which
/// validates with the step's residuals and inputs in its provenance.
pub fn accept(outcome: &StepOutcome, set: &mut CalibrationSet) {
    assert!(outcome.passes(), "{:?}", outcome.checks.iter().map(|f| f.to_string()).collect::<Vec<_>>());
    for name in outcome.residuals.keys() {
        assert!(RESIDUAL_UNITS.iter().any(|u| name.ends_with(u)), "{name}");
    }
    assert!(!outcome.inputs.is_empty());
    (outcome.apply)(set);
    let p = set.provenance.as_mut().unwrap();
    p.residuals.extend(outcome.residuals.clone());
    p.inputs.extend(outcome.inputs.clone());
    set.validate().unwrap();
}

/// A check's value by name.
pub fn check(outcome: &StepOutcome, name: &str) -> f64 {
    outcome.checks.iter().find(|f| f.name == name).unwrap_or_else(|| panic!("no check {name}")).value
}
