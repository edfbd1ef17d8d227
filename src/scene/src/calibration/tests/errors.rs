use super::fixture::*;
use crate::calibration::*;
use crate::input_error::{InputError, InputErrorKind as K};

fn load_text(text: &str) -> Result<CalibrationSet, CalibrationError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, text).unwrap();
    CalibrationSet::load(&path)
}

fn input(e: CalibrationError) -> InputError {
    match e {
        CalibrationError::Input(i) => i,
        other => panic!("expected an input error, got {other}"),
    }
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.trim_start().starts_with(needle)).expect(needle) + 1
}

/// A small valid file (no sidecars) to edit.
fn base() -> String {
    let mut set = CalibrationSet::new("sim", provenance());
    set.cameras = vec![camera("cam0", false)];
    set.projector_response = Some(projector_response());
    set.to_toml().unwrap()
}

#[test]
fn an_unknown_key_names_the_field_and_line() {
    let text = base().replace("electrons_per_count = 0.61", "electrons_per_count = 0.61\ncolour_temp = 5");
    let e = input(load_text(&text).unwrap_err());
    assert_eq!(e.kind, K::UnknownKey, "{e}");
    assert_eq!(e.field.as_deref(), Some("colour_temp"));
    assert_eq!(e.location.map(|l| l.line), Some(line_of(&text, "colour_temp")));
}

#[test]
fn a_missing_key_names_the_field() {
    let text = base().replace("full_well_electrons = 10500.0\n", "");
    let e = input(load_text(&text).unwrap_err());
    assert_eq!(e.kind, K::MissingKey, "{e}");
    assert_eq!(e.field.as_deref(), Some("full_well_electrons"));
    assert!(e.location.is_some(), "{e}");
}

#[test]
fn a_wrong_unit_key_names_the_key_to_use_and_the_line() {
    let text = base().replace("fx_px = ", "fx_mm = ");
    let e = input(load_text(&text).unwrap_err());
    assert_eq!(e.kind, K::Unit, "{e}");
    assert!(e.reason.contains("fx_px"), "{e}");
    assert_eq!(e.location.map(|l| l.line), Some(line_of(&text, "fx_mm")));
    let text = base().replace("read_noise_electrons = ", "read_noise = ");
    let e = input(load_text(&text).unwrap_err());
    assert_eq!(e.kind, K::Unit, "{e}");
    assert!(e.reason.contains("read_noise_electrons"), "{e}");
}

#[test]
fn a_residual_without_a_unit_is_refused_at_its_line() {
    let text = base().replace("reprojection_rms_px = ", "reprojection_rms = ");
    let e = input(load_text(&text).unwrap_err());
    assert_eq!(e.kind, K::Unit, "{e}");
    assert_eq!(e.field.as_deref(), Some("provenance.residuals.reprojection_rms"));
    assert_eq!(e.location.map(|l| l.line), Some(line_of(&text, "reprojection_rms =")));
}

#[test]
fn a_value_fault_is_located_inside_the_right_camera() {
    let mut set = CalibrationSet::new("sim", provenance());
    set.cameras = vec![camera("cam0", false), camera("cam1", false)];
    let text = set.to_toml().unwrap();
    // Break the second camera's gain only.
    let at = text.rfind("electrons_per_count = 0.61").unwrap();
    let text = format!("{}electrons_per_count = -1.0{}", &text[..at], &text[at + "electrons_per_count = 0.61".len()..]);
    let e = input(load_text(&text).unwrap_err());
    assert_eq!(e.field.as_deref(), Some("cameras[1].photon_transfer.electrons_per_count"), "{e}");
    let want = text.lines().position(|l| l.starts_with("electrons_per_count = -1.0")).unwrap() + 1;
    assert_eq!(e.location.map(|l| l.line), Some(want));
    assert!(e.to_string().starts_with(e.file.as_str()), "{e}");
}

#[test]
fn a_non_monotonic_projector_response_is_refused() {
    let mut set = CalibrationSet::new("sim", provenance());
    let mut g = projector_response();
    g.green_rel[100] = g.green_rel[98];
    set.projector_response = Some(g);
    let e = input(set.to_toml().unwrap_err());
    assert_eq!(e.field.as_deref(), Some("projector_response.green_rel"));
    assert!(e.reason.contains("not monotonic") && e.reason.contains("g(100/255)"), "{e}");
}

#[test]
fn a_singular_mixing_matrix_is_refused_with_its_condition_number() {
    let mut set = CalibrationSet::new("sim", provenance());
    let mut cam = camera("cam0", false);
    cam.mixing = Some(Mixing { format_version: 1, camera_from_projector: [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]] });
    set.cameras = vec![cam];
    let e = input(set.to_toml().unwrap_err());
    assert_eq!(e.field.as_deref(), Some("cameras[0].mixing.camera_from_projector"));
    assert!(e.reason.contains("singular"), "{e}");
    // Nearly singular is refused too; merely skewed is not.
    let near = Mixing { format_version: 1, camera_from_projector: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1e-9]] };
    assert!(near.validate().is_err());
    let skew = Mixing { format_version: 1, camera_from_projector: [[1.0, 0.5, 0.2], [0.3, 1.0, 0.4], [0.1, 0.2, 1.0]] };
    assert!(skew.validate().is_ok());
}

#[test]
fn an_unsupported_table_version_is_named() {
    let text = base().replacen("format_version = 1\n", "format_version = 9\n", 1);
    let e = input(load_text(&text).unwrap_err());
    assert!(e.field.as_deref().unwrap().ends_with("format_version"), "{e}");
    assert!(e.reason.contains("9 is not supported"), "{e}");
}

#[test]
fn require_on_a_partial_set_names_the_table_and_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut set = CalibrationSet::new("sim", provenance());
    let mut cam = CameraCalibration::named("cam0");
    cam.intrinsics = camera("cam0", false).intrinsics;
    set.cameras = vec![cam];
    let saved = set.save(dir.path(), "partial").unwrap();
    let loaded = CalibrationSet::load(&saved.toml_path).unwrap();
    assert!(loaded.require_intrinsics("cam0").is_ok());
    let e = loaded.require_photon_transfer("cam0").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("cameras (name = \"cam0\").photon_transfer") && msg.contains("partial.toml"), "{msg}");
    let e = loaded.require_pan_tilt().unwrap_err();
    assert!(matches!(&e, CalibrationError::MissingTable { table, .. } if table == "pan_tilt"), "{e}");
    let e = loaded.require_intrinsics("cam9").unwrap_err();
    assert!(e.to_string().contains("cam9"), "{e}");
}

#[test]
fn a_corner_screen_without_its_fold_is_refused() {
    let mut s = screen();
    s.fold = None;
    let f = s.validate().unwrap_err();
    assert_eq!(f.field(), "fold");
    assert_eq!(f.kind, K::MissingKey);
}
