//! The conversation with a synthetic step (quick, and failing when told to): redo,
//! accept, skip, quit, the end of input, the save declined, the unattended retries.

use super::*;
use crate::bench::figure::{Bound, Figure, Kind};
use crate::wizard::step::{Apply, Preview};
use vilcap_scene::calibration::RegionScales;

/// Fails its check on attempt 0 when the steps file's seed is `FAIL_FIRST`, always when
/// it is `FAIL_ALWAYS`; fills `region_scales` with its attempt number.
fn synthetic(step: StepId, ctx: &StepContext) -> Result<StepOutcome, String> {
    let fails = ctx.seed == FAIL_ALWAYS || (ctx.seed == FAIL_FIRST && ctx.attempt == 0);
    let value = if fails { 2.0 } else { 0.5 };
    let attempt = ctx.attempt;
    let apply: Apply = Box::new(move |set| set.region_scales = Some(RegionScales { format_version: 1, scales_counts_per_sec: vec![1.0 + f64::from(attempt)] }));
    Ok(StepOutcome {
        checks: vec![Figure::new("synthetic_rms_px", value, "px", Bound::AtMost(1.0), Kind::Accuracy)],
        residuals: [("rms_px".to_string(), value)].into(),
        inputs: vec![format!("{}: synthetic", step.name())],
        notes: vec![],
        preview: Some(Preview { width_px: 8, height_px: 4, grey: vec![0.5; 32], caption: "synthetic".into() }),
        apply,
    })
}

struct Fixture {
    _tmp: tempfile::TempDir,
    cfg: WizardConfig,
    rig_text: String,
}

fn fixture(steps_toml: &str, unattended: bool) -> Fixture {
    let tmp = tempfile::tempdir().unwrap();
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration/twin");
    for f in ["rig.toml", "calibration.toml"] {
        std::fs::copy(repo.join(f), tmp.path().join(f)).unwrap();
    }
    let rig_path = tmp.path().join("rig.toml");
    let cfg = WizardConfig {
        rig: LoadedRig::load(&rig_path).unwrap(),
        work_dir: tmp.path().join("wizard"),
        rig_path: rig_path.clone(),
        steps: StepsFile::parse(steps_toml, "steps.toml").unwrap(),
        camera: "cam0".into(),
        unattended,
        threads: 1,
        runner: synthetic,
    };
    let rig_text = std::fs::read_to_string(&rig_path).unwrap();
    Fixture { _tmp: tmp, cfg, rig_text }
}

fn converse(f: &Fixture, answers: &str) -> (Result<WizardEnd, WizardError>, String) {
    let mut out = Vec::new();
    let end = Wizard::new(&f.cfg, answers.as_bytes(), &mut out).run();
    (end, String::from_utf8(out).unwrap())
}

fn saved_set(f: &Fixture) -> vilcap_scene::calibration::CalibrationSet {
    LoadedRig::load(&f.cfg.rig_path).unwrap().load_calibration().unwrap().unwrap()
}

fn unchanged(f: &Fixture) -> bool {
    std::fs::read_to_string(&f.cfg.rig_path).unwrap() == f.rig_text
}

const ONE_STEP: &str = "format_version = 1\nsteps = [\"dark\"]\n";
const FAIL_FIRST: u64 = 1;
const FAIL_ALWAYS: u64 = 2;
const ONE_FAILING_FIRST: &str = "format_version = 1\nseed = 1\nsteps = [\"dark\"]\n";

#[test]
fn a_redo_then_accept_saves_the_second_attempt_and_says_so() {
    let f = fixture(ONE_STEP, false);
    let (end, said) = converse(&f, "\nr\na\ny\n");
    assert!(matches!(end, Ok(WizardEnd::Saved(_))), "{end:?}\n{said}");
    assert!(said.contains("measuring (attempt 2)") && said.contains("synthetic_rms_px: 0.5 px (bound ≤ 1 px, pass)"), "{said}");
    assert!(said.contains("|++++++++|"), "the preview is drawn at mid grey:\n{said}");
    let set = saved_set(&f);
    assert_eq!(set.region_scales.unwrap().scales_counts_per_sec, vec![2.0], "the second attempt's table");
    let p = set.provenance.unwrap();
    assert!(p.inputs.contains(&"dark: accepted on attempt 2".to_string()), "{:?}", p.inputs);
    assert_eq!(p.residuals.get("dark.rms_px"), Some(&0.5));
    assert!(!unchanged(&f));
}

#[test]
fn a_failing_step_defaults_to_redo_and_can_be_accepted_anyway() {
    let f = fixture(ONE_FAILING_FIRST, false);
    // Enter on the failed attempt redoes it; the second passes and Enter accepts.
    let (end, said) = converse(&f, "\n\n\n\n");
    assert!(matches!(end, Ok(WizardEnd::Saved(_))), "{end:?}\n{said}");
    assert!(said.contains("Some checks FAIL") && said.contains("fail)"), "{said}");
    assert_eq!(saved_set(&f).region_scales.unwrap().scales_counts_per_sec, vec![2.0]);

    let f = fixture("format_version = 1\nseed = 2\nsteps = [\"dark\"]\n", false);
    let (end, said) = converse(&f, "\nx\na\n\n");
    assert!(matches!(end, Ok(WizardEnd::Saved(_))), "{end:?}\n{said}");
    assert!(said.contains("`x`: answer a, r, s or q"), "{said}");
}

#[test]
fn quitting_skipping_everything_declining_or_closing_the_input_saves_nothing() {
    for (answers, why) in [("q\n", "quit before saving"), ("\nq\n", "quit before saving"), ("s\n", "no step accepted"), ("\n\nn\n", "not saved"), ("\n", "quit before saving"), ("", "quit before saving")] {
        let f = fixture(ONE_STEP, false);
        let (end, said) = converse(&f, answers);
        match end {
            Ok(WizardEnd::NothingSaved { reason }) => assert_eq!(reason, why, "answers {answers:?}:\n{said}"),
            other => panic!("answers {answers:?}: {other:?}\n{said}"),
        }
        assert!(unchanged(&f), "answers {answers:?}: the rig file changed");
        assert!(said.contains("nothing saved"), "{said}");
    }
}

#[test]
fn unattended_redoes_a_failing_step_and_fails_after_its_attempts() {
    let f = fixture(ONE_FAILING_FIRST, true);
    let (end, said) = converse(&f, "");
    assert!(matches!(end, Ok(WizardEnd::Saved(_))), "{end:?}\n{said}");
    assert!(said.contains("checks failed; redoing (2 of 3 attempts)"), "{said}");

    let f = fixture("format_version = 1\nseed = 2\nsteps = [\"dark\"]\nmax_attempts = 2\n", true);
    let (end, said) = converse(&f, "");
    match end {
        Err(e @ WizardError::StepFailed { attempts: 2, .. }) => assert!(e.to_string().contains("synthetic_rms_px: 2 px (bound ≤ 1 px, fail)"), "{e}"),
        other => panic!("{other:?}\n{said}"),
    }
    assert!(unchanged(&f));
}

#[test]
fn p_shows_the_camera_now_as_often_as_asked_before_the_step_starts() {
    let f = fixture(ONE_STEP, false);
    let (end, said) = converse(&f, "p\np\n\na\ny\n");
    assert!(matches!(end, Ok(WizardEnd::Saved(_))), "{end:?}\n{said}");
    assert_eq!(said.matches("camera preview (the capped lens now").count(), 2, "{said}");
    for k in [1, 2] {
        assert!(f.cfg.work_dir.join(format!("preview/dark-live-{k}.png")).is_file(), "live frame {k}");
    }
    // A step without a camera view says so and still runs.
    let f = fixture("format_version = 1\nsteps = [\"registration\"]\n", false);
    let (end, said) = converse(&f, "p\n\na\ny\n");
    assert!(matches!(end, Ok(WizardEnd::Saved(_))), "{end:?}\n{said}");
    assert!(said.contains("no preview: the registration's data come from the scanner"), "{said}");
}
