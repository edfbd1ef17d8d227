//! What a run's committed journal says has been done: the state a resumed session
//! starts from. Only committed documents count; a partial pose is captured again.

use crate::plan::Plan;
use crate::records::{read_journal, ChoiceDoc, Document, ExitStatus, RecordsError, RunDir};
use std::collections::{BTreeMap, BTreeSet};
use vilcap_api::PanTiltPosition;

/// The plan as compiled, written before the journal's first document.
pub const PLAN_FILE: &str = "plan.json";
pub const PLAN_FILE_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, Default)]
pub struct Progress {
    pub committed_poses: BTreeSet<usize>,
    pub choices: BTreeMap<usize, ChoiceDoc>,
    /// Next free event sequence number.
    pub next_seq: u64,
    pub events_per_stream: BTreeMap<String, u64>,
    pub last_pan_tilt: Option<PanTiltPosition>,
    /// The exit status of the last session, where it closed its records.
    pub last_exit: Option<ExitStatus>,
    /// Per camera, the lamp's reference from the committed poses' witness cards
    /// (engine/lamp.rs), rebuilt pose by pose in commit order.
    pub lamp: BTreeMap<String, crate::engine::lamp::LampTracker>,
}

impl Progress {
    pub fn fresh() -> Self {
        Progress { next_seq: 1, ..Default::default() }
    }
}

pub struct Replayed {
    pub plan: Plan,
    pub run_id: String,
    pub progress: Progress,
    /// Whether the start document is committed. A run whose first append was torn has
    /// only its `plan.json`; resuming it starts it.
    pub started: bool,
    /// Documents after the last commit boundary (a partial pose) or a torn line.
    pub uncommitted_tail: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Records(#[from] RecordsError),
    #[error("{path}: the journal has no start document and the run has no plan.json")]
    NoStart { path: String },
    #[error("{path}: {reason}")]
    BadPlan { path: String, reason: String },
}

/// Which simulator a dry run runs on. Recorded in `plan.json` so that a resumed or
/// recovered run takes the same one (its records then equal an uninterrupted run's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DrySimulator {
    /// The digital twin: cameras render the rig's `[world]` through the sensor model.
    Twin,
    /// The plain simulators: timing and a flat picture, no rendering (fast schedule
    /// checks). Run folders written before the choice existed ran on these.
    #[default]
    Plain,
}

impl DrySimulator {
    pub fn describe(self) -> &'static str {
        match self {
            DrySimulator::Twin => "the digital twin (rendered camera frames)",
            DrySimulator::Plain => "the plain simulators (no rendering)",
        }
    }
}

/// What `plan.json` holds: the plan as compiled, whether it runs on simulators, and
/// on which.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PlanFile {
    pub format_version: u32,
    pub dry_run: bool,
    /// Meaningful for dry runs only; absent in older run folders (= plain).
    #[serde(default)]
    pub dry_simulator: DrySimulator,
    /// The folder the rig file was loaded from (where the twin finds the object's
    /// `mesh_file` again on resume); none for an embedded rig.
    #[serde(default)]
    pub rig_folder: Option<std::path::PathBuf>,
    pub plan: Plan,
}

pub fn read_plan_file(run: &RunDir) -> Result<PlanFile, ReplayError> {
    let path = run.abs(PLAN_FILE);
    let text = std::fs::read_to_string(&path).map_err(|_| ReplayError::NoStart { path: run.path.display().to_string() })?;
    let file: PlanFile =
        serde_json::from_str(&text).map_err(|e| ReplayError::BadPlan { path: path.display().to_string(), reason: e.to_string() })?;
    if file.format_version != PLAN_FILE_FORMAT_VERSION {
        return Err(ReplayError::BadPlan {
            path: path.display().to_string(),
            reason: format!("format version {} (this build reads {PLAN_FILE_FORMAT_VERSION})", file.format_version),
        });
    }
    Ok(file)
}

pub fn replay(run: &RunDir) -> Result<Replayed, ReplayError> {
    let contents = if run.journal_path().exists() {
        read_journal(&run.journal_path())?
    } else {
        crate::records::JournalContents { docs: Vec::new(), committed_docs: 0, committed_len_bytes: 0, total_len_bytes: 0, torn_tail: false }
    };
    let uncommitted_tail = contents.torn_tail || contents.committed_docs < contents.docs.len();
    let docs = &contents.docs[..contents.committed_docs];
    let mut plan = None;
    let mut run_id = String::new();
    let mut p = Progress::fresh();
    for doc in docs {
        match doc {
            Document::Start(s) => {
                plan = Some(s.plan.clone());
                run_id = s.run_id.clone();
            }
            Document::Choice(c) => {
                p.choices.insert(c.pose_index, c.clone());
            }
            Document::Event(e) => {
                *p.events_per_stream.entry(e.stream.clone()).or_insert(0) += 1;
                if let crate::records::EventData::PoseResult { camera, card_cell_rates_counts_per_sec: rates, .. } = &e.data {
                    if !rates.is_empty() {
                        p.lamp.entry(camera.clone()).or_default().factor(rates);
                    }
                }
            }
            Document::Checkpoint(c) => {
                p.committed_poses.insert(c.pose_index);
                p.next_seq = c.next_seq_num;
                p.last_pan_tilt = Some(c.pan_tilt);
                p.last_exit = None;
            }
            Document::Stop(s) => p.last_exit = Some(s.exit_status),
            Document::Interruption(_) | Document::Latency(_) | Document::Descriptor(_) => {}
        }
    }
    let started = plan.is_some();
    let plan = match plan {
        Some(plan) => plan,
        None => {
            run_id = run.id.clone();
            read_plan_file(run)?.plan
        }
    };
    Ok(Replayed { plan, run_id, progress: p, started, uncommitted_tail })
}
