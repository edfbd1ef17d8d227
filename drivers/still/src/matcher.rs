//! Files to plan steps. The rules (README.md says the same):
//!
//! 1. **Order.** Files are taken in the order given (a folder's arrival order, an import's
//!    file-name or list order); plan steps in the order given. Capture times must not go
//!    backwards along that order: a file captured before the file ahead of it is
//!    [`MatchError::OutOfOrder`] (equal times are allowed: two shots within one second
//!    without SubSecTimeOriginal). Files without a capture time are not checked.
//! 2. **Exposure.** A file matches a step when its EXIF exposure is within the tolerance
//!    of the step's, in stops (cameras report nominal values: 1/60 s for a 1/64 s
//!    shutter, 0.09 stops off).
//! 3. **Alignment.** When the counts agree and every pair matches, the files pair with the
//!    steps one to one. Otherwise the pairing is the alignment with the fewest faults
//!    (a mismatched pair, a step without a file, a file without a step each count one;
//!    edit distance), so that one missing shot reads as [`MatchError::MissingFile`] and
//!    not as a mismatch on every step after it. On equal counts the alignment prefers a
//!    pairing, then a missing file, then an extra one. The first fault along the sequence
//!    is the error; [`match_problems`] lists them all.

use crate::capture_time::CapturedAt;
use crate::load::StillRecord;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// One planned still: its index in the plan and the exposure the file must have.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedStill {
    pub index: usize,
    pub exposure_secs: f64,
}

/// How far a file's exposure may be from the plan's, in stops (factors of two).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExposureTolerance {
    pub stops: f64,
}

impl Default for ExposureTolerance {
    /// A sixth of a stop is the rounding of 1/3-stop nominal values; 0.2 leaves a margin.
    fn default() -> Self {
        ExposureTolerance { stops: 0.2 }
    }
}

impl ExposureTolerance {
    /// Signed stops from `planned` to `actual` (positive: the file was exposed longer).
    pub fn stops_between(actual_secs: f64, planned_secs: f64) -> f64 {
        (actual_secs / planned_secs).log2()
    }

    pub fn accepts(&self, actual_secs: f64, planned_secs: f64) -> bool {
        Self::stops_between(actual_secs, planned_secs).abs() <= self.stops
    }
}

/// A file paired with its plan step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepMatch {
    pub step_index: usize,
    /// Position of the file in the sequence given.
    pub file_position: usize,
    pub path: PathBuf,
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum MatchError {
    #[error("{}: captured {captured_at}, earlier than {} ({previous_captured_at}) which comes before it: the files are out of capture order", path.display(), previous_path.display())]
    OutOfOrder { path: PathBuf, captured_at: CapturedAt, previous_path: PathBuf, previous_captured_at: CapturedAt },

    #[error("{}: EXIF exposure {file_exposure_secs} s for plan step {step_index}, which plans {planned_exposure_secs} s ({stops:+.2} stops; tolerance ±{tolerance_stops})", path.display())]
    ExposureMismatch { path: PathBuf, step_index: usize, file_exposure_secs: f64, planned_exposure_secs: f64, stops: f64, tolerance_stops: f64 },

    #[error("plan step {step_index} ({planned_exposure_secs} s) has no file{}", after_text(after))]
    MissingFile { step_index: usize, planned_exposure_secs: f64, after: Option<PathBuf> },

    #[error("{}: extra file ({file_exposure_secs} s) that no plan step takes{}", path.display(), after_step.map(|s| format!(", after the file of step {s}")).unwrap_or_default())]
    ExtraFile { path: PathBuf, file_exposure_secs: f64, after_step: Option<usize> },

    #[error("plan: {reason}")]
    InvalidPlan { reason: String },
}

fn after_text(after: &Option<PathBuf>) -> String {
    after.as_ref().map(|p| format!(" (expected after {})", p.display())).unwrap_or_else(|| " (expected first)".into())
}

impl MatchError {
    /// A short machine-readable cause, for journals and tests.
    pub fn cause(&self) -> &'static str {
        match self {
            MatchError::OutOfOrder { .. } => "out-of-order",
            MatchError::ExposureMismatch { .. } => "exposure-mismatch",
            MatchError::MissingFile { .. } => "missing-file",
            MatchError::ExtraFile { .. } => "extra-file",
            MatchError::InvalidPlan { .. } => "invalid-plan",
        }
    }
}

/// Above this many alignment cells the search is not run and the pairing is positional
/// (a multiplexed capture has hundreds of frames per pose, not thousands of thousands).
const MAX_ALIGNMENT_CELLS: usize = 16_000_000;

/// Pairs files with plan steps, or says what is wrong first.
pub fn match_to_steps<S: StillRecord>(files: &[S], steps: &[PlannedStill], tolerance: ExposureTolerance) -> Result<Vec<StepMatch>, MatchError> {
    let (matches, problems) = align(files, steps, tolerance)?;
    match problems.into_iter().next() {
        Some(first) => Err(first),
        None => Ok(matches),
    }
}

/// Every fault of the best alignment, in sequence order (empty when all match).
pub fn match_problems<S: StillRecord>(files: &[S], steps: &[PlannedStill], tolerance: ExposureTolerance) -> Vec<MatchError> {
    match align(files, steps, tolerance) {
        Ok((_, problems)) => problems,
        Err(e) => vec![e],
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Pair,
    MissingFile,
    ExtraFile,
}

fn align<S: StillRecord>(files: &[S], steps: &[PlannedStill], tolerance: ExposureTolerance) -> Result<(Vec<StepMatch>, Vec<MatchError>), MatchError> {
    check_plan(steps, tolerance)?;
    let mut problems = order_problems(files);
    let ok = |f: usize, s: usize| tolerance.accepts(files[f].exif().exposure_secs, steps[s].exposure_secs);
    let (n, m) = (files.len(), steps.len());
    let ops = if n == m && (0..n).all(|i| ok(i, i)) {
        vec![Op::Pair; n]
    } else if (n + 1).saturating_mul(m + 1) <= MAX_ALIGNMENT_CELLS {
        best_alignment(n, m, ok)
    } else {
        let mut ops = vec![Op::Pair; n.min(m)];
        ops.extend(std::iter::repeat_n(Op::MissingFile, m.saturating_sub(n)));
        ops.extend(std::iter::repeat_n(Op::ExtraFile, n.saturating_sub(m)));
        ops
    };

    let (mut f, mut s) = (0usize, 0usize);
    let mut matches = Vec::new();
    let mut last_file: Option<&Path> = None;
    let mut last_step: Option<usize> = None;
    for op in ops {
        match op {
            Op::Pair => {
                let (file, step) = (&files[f], &steps[s]);
                let actual = file.exif().exposure_secs;
                if !ok(f, s) {
                    problems.push(MatchError::ExposureMismatch {
                        path: file.path().into(),
                        step_index: step.index,
                        file_exposure_secs: actual,
                        planned_exposure_secs: step.exposure_secs,
                        stops: ExposureTolerance::stops_between(actual, step.exposure_secs),
                        tolerance_stops: tolerance.stops,
                    });
                }
                matches.push(StepMatch { step_index: step.index, file_position: f, path: file.path().into() });
                last_file = Some(file.path());
                last_step = Some(step.index);
                f += 1;
                s += 1;
            }
            Op::MissingFile => {
                problems.push(MatchError::MissingFile {
                    step_index: steps[s].index,
                    planned_exposure_secs: steps[s].exposure_secs,
                    after: last_file.map(Path::to_path_buf),
                });
                last_step = Some(steps[s].index);
                s += 1;
            }
            Op::ExtraFile => {
                problems.push(MatchError::ExtraFile {
                    path: files[f].path().into(),
                    file_exposure_secs: files[f].exif().exposure_secs,
                    after_step: last_step,
                });
                last_file = Some(files[f].path());
                f += 1;
            }
        }
    }
    Ok((matches, problems))
}

fn check_plan(steps: &[PlannedStill], tolerance: ExposureTolerance) -> Result<(), MatchError> {
    if !(tolerance.stops.is_finite() && tolerance.stops >= 0.0) {
        return Err(MatchError::InvalidPlan { reason: format!("exposure tolerance {} stops is not a non-negative number", tolerance.stops) });
    }
    let mut seen = std::collections::HashSet::new();
    for (position, step) in steps.iter().enumerate() {
        if !(step.exposure_secs.is_finite() && step.exposure_secs > 0.0) {
            return Err(MatchError::InvalidPlan { reason: format!("step {} plans exposure {} s", step.index, step.exposure_secs) });
        }
        if !seen.insert(step.index) {
            return Err(MatchError::InvalidPlan { reason: format!("step index {} appears twice (again at position {position})", step.index) });
        }
    }
    Ok(())
}

/// Capture times going backwards, each against the latest-dated file before it.
fn order_problems<S: StillRecord>(files: &[S]) -> Vec<MatchError> {
    let mut problems = Vec::new();
    let mut previous: Option<(&Path, CapturedAt)> = None;
    for file in files {
        let Some(at) = file.exif().captured_at else { continue };
        if let Some((prev_path, prev_at)) = previous {
            if at.secs_since(&prev_at) < 0.0 {
                problems.push(MatchError::OutOfOrder { path: file.path().into(), captured_at: at, previous_path: prev_path.into(), previous_captured_at: prev_at });
                continue;
            }
        }
        previous = Some((file.path(), at));
    }
    problems
}

/// The alignment with the fewest faults (edit distance, O(n·m)), as a sequence of ops.
/// Costs are of suffixes so that the walk goes forward and, on ties, pairs early and
/// puts faults late (with equal exposures, a short sequence lacks its last shot).
fn best_alignment(n: usize, m: usize, ok: impl Fn(usize, usize) -> bool) -> Vec<Op> {
    // cost[i][j]: faults aligning files[i..] with steps[j..].
    let w = m + 1;
    let mut cost = vec![0u32; (n + 1) * w];
    for i in (0..=n).rev() {
        for j in (0..=m).rev() {
            cost[i * w + j] = if i == n {
                (m - j) as u32
            } else if j == m {
                (n - i) as u32
            } else {
                let pair = cost[(i + 1) * w + j + 1] + u32::from(!ok(i, j));
                let missing = cost[i * w + j + 1] + 1;
                let extra = cost[(i + 1) * w + j] + 1;
                pair.min(missing).min(extra)
            };
        }
    }
    // On ties prefer a pair, then a missing file, then an extra one.
    let (mut i, mut j) = (0, 0);
    let mut ops = Vec::with_capacity(n + m);
    while i < n || j < m {
        let here = cost[i * w + j];
        if i < n && j < m && here == cost[(i + 1) * w + j + 1] + u32::from(!ok(i, j)) {
            ops.push(Op::Pair);
            i += 1;
            j += 1;
        } else if j < m && here == cost[i * w + j + 1] + 1 {
            ops.push(Op::MissingFile);
            j += 1;
        } else {
            ops.push(Op::ExtraFile);
            i += 1;
        }
    }
    ops
}
