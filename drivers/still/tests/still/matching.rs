//! Files to plan steps: order, capture time, exposure; each fault names file and step.

use crate::support::*;
use std::path::PathBuf;
use vilcap_still::{match_problems, match_to_steps, ExposureTolerance, ImportError, MatchError, PhotoSet, PlannedStill};

const PLAN: [f64; 4] = [1.0 / 250.0, 1.0 / 125.0, 1.0 / 60.0, 1.0 / 30.0];

fn plan() -> Vec<PlannedStill> {
    PLAN.iter().enumerate().map(|(i, &e)| PlannedStill { index: 10 + i, exposure_secs: e }).collect()
}

/// Writes shots (exposure, capture second) as IMG_0001.dng … in a fresh folder.
fn shoot(shots: &[(f64, u32)]) -> (tempfile::TempDir, Vec<PathBuf>) {
    let dir = tempdir();
    let paths = shots.iter().enumerate().map(|(i, &(e, s))| put(dir.path(), &format!("IMG_{:04}.dng", i + 1), &step_shot(e, s))).collect();
    (dir, paths)
}

fn import(dir: &tempfile::TempDir) -> PhotoSet {
    PhotoSet::import(dir.path(), multiplexed()).unwrap()
}

#[test]
fn a_complete_sequence_pairs_file_by_file() {
    let (dir, paths) = shoot(&[(PLAN[0], 0), (PLAN[1], 1), (PLAN[2], 2), (PLAN[3], 3)]);
    let set = import(&dir);
    assert_eq!(set.files(), paths.as_slice());
    let matches = set.match_to_steps(&plan(), ExposureTolerance::default()).unwrap();
    let pairs: Vec<(usize, usize)> = matches.iter().map(|m| (m.step_index, m.file_position)).collect();
    assert_eq!(pairs, vec![(10, 0), (11, 1), (12, 2), (13, 3)]);
    assert_eq!(matches[2].path, paths[2]);
    // The frames themselves, in order, numbered.
    let frames: Vec<_> = import(&dir).map(|r| r.unwrap()).collect();
    assert_eq!(frames.iter().map(|f| f.frame.meta.sequence_number).collect::<Vec<_>>(), vec![1, 2, 3, 4]);
}

#[test]
fn nominal_exposures_within_the_tolerance_match() {
    // The camera reports 1/64 s as 1/60: 0.09 stops, inside the default 0.2.
    let (dir, _) = shoot(&[(PLAN[0], 0), (PLAN[1], 1), (1.0 / 64.0, 2), (PLAN[3], 3)]);
    assert!(import(&dir).match_to_steps(&plan(), ExposureTolerance::default()).is_ok());
    // A tolerance of zero does not accept it.
    let err = import(&dir).match_to_steps(&plan(), ExposureTolerance { stops: 0.0 }).unwrap_err();
    assert!(matches!(err, ImportError::Match(MatchError::ExposureMismatch { step_index: 12, .. })), "{err}");
}

#[test]
fn an_exposure_off_the_plan_names_the_file_and_the_step() {
    let (dir, paths) = shoot(&[(PLAN[0], 0), (PLAN[1], 1), (1.0 / 15.0, 2), (PLAN[3], 3)]);
    match import(&dir).match_to_steps(&plan(), ExposureTolerance::default()).unwrap_err() {
        ImportError::Match(MatchError::ExposureMismatch { path, step_index, file_exposure_secs, planned_exposure_secs, stops, .. }) => {
            assert_eq!(path, paths[2]);
            assert_eq!(step_index, 12);
            assert_eq!(file_exposure_secs, 1.0 / 15.0);
            assert_eq!(planned_exposure_secs, 1.0 / 60.0);
            assert!((stops - 2.0).abs() < 1e-9, "{stops}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_shot_is_a_missing_file_not_a_run_of_mismatches() {
    // The 1/125 s shot was never taken.
    let (dir, paths) = shoot(&[(PLAN[0], 0), (PLAN[2], 2), (PLAN[3], 3)]);
    let headers = import(&dir).headers().unwrap();
    match match_to_steps(&headers, &plan(), ExposureTolerance::default()).unwrap_err() {
        MatchError::MissingFile { step_index, planned_exposure_secs, after } => {
            assert_eq!(step_index, 11);
            assert_eq!(planned_exposure_secs, PLAN[1]);
            assert_eq!(after, Some(paths[0].clone()));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(match_problems(&headers, &plan(), ExposureTolerance::default()).len(), 1);
    // The last shot missing: the error says so and names the step.
    let (dir, _) = shoot(&[(PLAN[0], 0), (PLAN[1], 1), (PLAN[2], 2)]);
    let err = import(&dir).match_to_steps(&plan(), ExposureTolerance::default()).unwrap_err();
    assert!(matches!(err, ImportError::Match(MatchError::MissingFile { step_index: 13, .. })), "{err}");
    assert!(err.to_string().contains("plan step 13"), "{err}");
}

#[test]
fn an_extra_shot_is_an_extra_file_naming_it() {
    // A test shot at 1/8 s between steps 11 and 12.
    let (dir, paths) = shoot(&[(PLAN[0], 0), (PLAN[1], 1), (1.0 / 8.0, 2), (PLAN[2], 3), (PLAN[3], 4)]);
    match import(&dir).match_to_steps(&plan(), ExposureTolerance::default()).unwrap_err() {
        ImportError::Match(MatchError::ExtraFile { path, file_exposure_secs, after_step }) => {
            assert_eq!(path, paths[2]);
            assert_eq!(file_exposure_secs, 1.0 / 8.0);
            assert_eq!(after_step, Some(11));
        }
        other => panic!("{other:?}"),
    }
    // An extra shot at the end.
    let (dir, paths) = shoot(&[(PLAN[0], 0), (PLAN[1], 1), (PLAN[2], 2), (PLAN[3], 3), (PLAN[3], 4)]);
    let err = import(&dir).match_to_steps(&plan(), ExposureTolerance::default()).unwrap_err();
    assert!(matches!(&err, ImportError::Match(MatchError::ExtraFile { path, after_step: Some(13), .. }) if *path == paths[4]), "{err}");
}

#[test]
fn files_out_of_capture_order_are_refused_naming_both() {
    // File names say 1, 2, 3, 4; the camera's clock says the third was taken first.
    let (dir, paths) = shoot(&[(PLAN[0], 10), (PLAN[1], 11), (PLAN[2], 5), (PLAN[3], 13)]);
    match import(&dir).match_to_steps(&plan(), ExposureTolerance::default()).unwrap_err() {
        ImportError::Match(MatchError::OutOfOrder { path, captured_at, previous_path, previous_captured_at }) => {
            assert_eq!(path, paths[2]);
            assert_eq!(previous_path, paths[1]);
            assert_eq!((captured_at.second, previous_captured_at.second), (5, 11));
        }
        other => panic!("{other:?}"),
    }
    // A list in capture order is accepted as it is given.
    let files = vec![paths[0].clone(), paths[1].clone(), paths[3].clone()];
    let set = PhotoSet::import(files, multiplexed()).unwrap();
    let steps = [plan()[0], plan()[1], plan()[3]];
    assert!(set.match_to_steps(&steps, ExposureTolerance::default()).is_ok());
}

#[test]
fn equal_capture_times_without_subseconds_are_in_order() {
    let (dir, _) = shoot(&[(PLAN[0], 1), (PLAN[1], 1), (PLAN[2], 1), (PLAN[3], 1)]);
    assert!(import(&dir).match_to_steps(&plan(), ExposureTolerance::default()).is_ok());
}

#[test]
fn a_plan_with_a_repeated_index_or_no_exposure_is_refused() {
    let (dir, _) = shoot(&[(PLAN[0], 0)]);
    let headers = import(&dir).headers().unwrap();
    let twice = [PlannedStill { index: 1, exposure_secs: 0.01 }, PlannedStill { index: 1, exposure_secs: 0.02 }];
    assert_eq!(match_to_steps(&headers, &twice, ExposureTolerance::default()).unwrap_err().cause(), "invalid-plan");
    let zero = [PlannedStill { index: 1, exposure_secs: 0.0 }];
    assert_eq!(match_to_steps(&headers, &zero, ExposureTolerance::default()).unwrap_err().cause(), "invalid-plan");
}

#[test]
fn an_import_that_holds_a_jpeg_fails_on_that_file() {
    let (dir, _) = shoot(&[(PLAN[0], 0), (PLAN[1], 1)]);
    let jpg = put_bytes(dir.path(), "IMG_0003.jpg", &vilcap_still::fixtures::jpeg_bytes(8, 8, Some(&shot())).unwrap());
    let err = import(&dir).match_to_steps(&plan()[..3], ExposureTolerance::default()).unwrap_err();
    assert!(matches!(&err, ImportError::Still(e) if e.path() == jpg && e.cause() == "non-linear"), "{err}");
}
