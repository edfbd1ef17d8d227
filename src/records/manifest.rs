//! `manifest.json`: a small summary of a run's state for `vilcap status` and for
//! humans. The journal is the truth; the manifest is rewritten atomically at each
//! state change and may lag it by one pose after a crash.

use super::documents::ExitStatus;
use super::error::{IoContext, RecordsError, RecordsResult};
use super::run_dir::RunDir;
use super::storage::{write_atomic, Storage};
use serde::{Deserialize, Serialize};

pub const MANIFEST_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunState {
    Running,
    Pausing,
    Paused,
    Suspended,
    Stopping,
    Done,
    Stopped,
    Halted,
    Failed,
    Broken,
    /// A run that crashed, after `recover` cleaned its folder.
    Interrupted,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format_version: u32,
    pub run_id: String,
    pub run_name: String,
    pub state: RunState,
    /// The process working on the run, while one is.
    pub pid: Option<u32>,
    pub sequence_source: String,
    pub rig_name: String,
    pub poses_planned: usize,
    pub poses_done: usize,
    pub events_committed: u64,
    pub exit_status: Option<ExitStatus>,
    pub reason: Option<String>,
    pub updated_utc: String,
}

pub fn write_manifest(
    storage: &dyn Storage,
    run: &RunDir,
    manifest: &Manifest,
) -> RecordsResult<()> {
    let path = run.manifest_path();
    let mut bytes = serde_json::to_vec_pretty(manifest).map_err(|e| RecordsError::Json {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    bytes.push(b'\n');
    write_atomic(storage, &path, &bytes)
}

pub fn read_manifest(run: &RunDir) -> RecordsResult<Manifest> {
    let path = run.manifest_path();
    let bytes = std::fs::read(&path).ctx(&path, "read manifest")?;
    serde_json::from_slice(&bytes).map_err(|e| RecordsError::Json {
        path,
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::storage::RealStorage;

    fn sample(run: &RunDir) -> Manifest {
        Manifest {
            format_version: MANIFEST_FORMAT_VERSION,
            run_id: run.id.clone(),
            run_name: run.name.clone(),
            state: RunState::Interrupted,
            pid: Some(1234),
            sequence_source: "seq.toml".into(),
            rig_name: "bench".into(),
            poses_planned: 10,
            poses_done: 3,
            events_committed: 42,
            exit_status: Some(ExitStatus::Paused),
            reason: Some("operator".into()),
            updated_utc: "2026-01-01T00:00:00.000Z".into(),
        }
    }

    #[test]
    fn manifest_round_trips_with_kebab_case_state() {
        let root = tempfile::tempdir().expect("tempdir");
        let run = RunDir::create(root.path(), "m").expect("run");
        let manifest = sample(&run);
        write_manifest(&RealStorage, &run, &manifest).expect("write");
        assert_eq!(read_manifest(&run).expect("read"), manifest);
        let text = std::fs::read_to_string(run.manifest_path()).expect("text");
        assert!(text.contains("\"state\": \"interrupted\""), "{text}");
        assert!(text.contains("\"exit_status\": \"paused\""), "{text}");
    }

    #[test]
    fn unreadable_manifest_is_a_json_error() {
        let root = tempfile::tempdir().expect("tempdir");
        let run = RunDir::create(root.path(), "m").expect("run");
        std::fs::write(run.manifest_path(), b"{").expect("write");
        let err = read_manifest(&run).expect_err("must fail");
        assert!(matches!(err, RecordsError::Json { .. }), "{err}");
    }
}
