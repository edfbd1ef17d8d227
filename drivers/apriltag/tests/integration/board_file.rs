//! Board files: strict keys, both formats, validated on load.

use crate::common::board_3x4;
use vilcap_apriltag::{AprilTagError, Board};

#[test]
fn toml_and_json_files_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let b = Board {
        first_id: 40,
        ..board_3x4()
    };
    for name in ["board.toml", "board.json"] {
        let path = dir.path().join(name);
        b.save(&path).unwrap();
        assert_eq!(Board::load(&path).unwrap(), b, "{name}");
    }
    let toml = std::fs::read_to_string(dir.path().join("board.toml")).unwrap();
    assert!(toml.contains("tag_size_m = 0.04"), "{toml}");
}

#[test]
fn unknown_or_missing_keys_are_refused() {
    let good = "rows = 3\ncols = 4\ntag_size_m = 0.04\ntag_spacing_m = 0.01\nfirst_id = 0\n";
    assert_eq!(Board::from_toml_str(good).unwrap(), board_3x4());
    let extra = format!("{good}tag_size_mm = 40\n");
    assert!(matches!(
        Board::from_toml_str(&extra),
        Err(AprilTagError::BoardToml(_))
    ));
    let missing = good.replace("first_id = 0\n", "");
    assert!(matches!(
        Board::from_toml_str(&missing),
        Err(AprilTagError::BoardToml(_))
    ));
    let json =
        r#"{"rows":3,"cols":4,"tag_size_m":0.04,"tag_spacing_m":0.01,"first_id":0,"size":1}"#;
    assert!(matches!(
        Board::from_json_str(json),
        Err(AprilTagError::BoardJson(_))
    ));
}

#[test]
fn invalid_board_in_a_file_is_refused_on_load() {
    let text = "rows = 3\ncols = 4\ntag_size_m = 0.04\ntag_spacing_m = 0.001\nfirst_id = 0\n";
    assert!(matches!(
        Board::from_toml_str(text),
        Err(AprilTagError::InvalidBoard { .. })
    ));
}

#[test]
fn unknown_extension_and_missing_file_are_typed_errors() {
    let dir = tempfile::tempdir().unwrap();
    let b = board_3x4();
    assert!(matches!(
        b.save(&dir.path().join("b.yaml")),
        Err(AprilTagError::UnknownBoardFormat { .. })
    ));
    assert!(matches!(
        Board::load(&dir.path().join("none.toml")),
        Err(AprilTagError::Io { .. })
    ));
}
