//! Bring a crashed run's folder back to its last committed state, so that resuming
//! it redoes the interrupted pose from scratch: cut the journal's uncommitted tail,
//! delete temp files, and delete EXR files that no committed event refers to (the
//! frames of a pose whose checkpoint never made it to disk).
//!
//! The manifest is left alone: the caller decides the new state and writes it.

use super::documents::{Document, EventData, EventDoc};
use super::error::{IoContext, RecordsResult};
use super::journal::{read_journal, truncate_uncommitted};
use super::run_dir::{RunDir, FRAMES_DIR, POSES_DIR};
use super::storage::{is_temp_file, Storage};
use std::collections::HashSet;
use std::fs;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecoverReport {
    /// Bytes cut off the journal (torn line plus uncommitted documents).
    pub torn_bytes: u64,
    pub uncommitted_docs: usize,
    /// Removed files, relative to the run folder, `/`-separated, sorted.
    pub orphans_removed: Vec<String>,
    /// The committed journal ends with a stop document: nothing was interrupted.
    pub already_closed: bool,
}

pub fn recover(run: &RunDir, storage: &dyn Storage) -> RecordsResult<RecoverReport> {
    let journal_path = run.journal_path();
    let truncated = truncate_uncommitted(&journal_path)?;
    let contents = read_journal(&journal_path)?;
    let committed = contents.committed();

    let referenced: HashSet<PathBuf> = committed
        .iter()
        .filter_map(referenced_file)
        .map(|rel| run.abs(rel))
        .collect();

    let mut doomed = Vec::new();
    collect_doomed(&run.path, false, &referenced, &mut doomed)?;
    for sub in [FRAMES_DIR, POSES_DIR] {
        let dir = run.path.join(sub);
        if dir.is_dir() {
            collect_doomed(&dir, true, &referenced, &mut doomed)?;
        }
    }

    let mut orphans_removed = Vec::with_capacity(doomed.len());
    for path in doomed {
        storage
            .remove_file(&path)
            .ctx(&path, "remove orphan file")?;
        orphans_removed.push(rel_string(&run.path, &path));
    }
    orphans_removed.sort();

    Ok(RecoverReport {
        torn_bytes: truncated.torn_bytes,
        uncommitted_docs: truncated.uncommitted_docs,
        orphans_removed,
        already_closed: matches!(committed.last(), Some(Document::Stop(_))),
    })
}

/// The run-relative file a committed document vouches for, if any.
fn referenced_file(doc: &Document) -> Option<&str> {
    match doc {
        Document::Event(EventDoc { data, .. }) => match data {
            EventData::Frame { file, .. } | EventData::RejectedFrame { file, .. } => file.as_deref(),
            EventData::PoseResult { file, .. } => Some(file.as_str()),
        },
        _ => None,
    }
}

/// Files under `dir` to delete: temp files always; unreferenced `.exr` files only
/// inside the frame and pose folders (`recurse` = true), never in the run root,
/// where the operator may keep files of their own.
fn collect_doomed(
    dir: &Path,
    recurse: bool,
    referenced: &HashSet<PathBuf>,
    doomed: &mut Vec<PathBuf>,
) -> RecordsResult<()> {
    for entry in fs::read_dir(dir).ctx(dir, "list folder")? {
        let entry = entry.ctx(dir, "list folder")?;
        let path = entry.path();
        // `file_type` does not follow symlinks: we never walk out of the run folder.
        let file_type = entry.file_type().ctx(&path, "inspect")?;
        if file_type.is_dir() {
            if recurse {
                collect_doomed(&path, true, referenced, doomed)?;
            }
            continue;
        }
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let orphan_exr = recurse
            && file_type.is_file()
            && path.extension().is_some_and(|e| e == "exr")
            && !referenced.contains(&path);
        if is_temp_file(&name) || orphan_exr {
            doomed.push(path);
        }
    }
    Ok(())
}

fn rel_string(root: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(root).unwrap_or(path);
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::documents::ExitStatus;
    use crate::records::journal::Journal;
    use crate::records::storage::{RealStorage, RecordingStorage, StorageOp};
    use crate::records::test_docs::{checkpoint, frame_event, pose_result_event, stop};
    use std::io::Write;

    fn touch(run: &RunDir, rel: &str) -> PathBuf {
        let path = run.prepare_file(rel).expect("prepare");
        fs::write(&path, b"x").expect("write");
        path
    }

    #[test]
    fn recover_cleans_torn_tail_orphans_and_temp_files_and_keeps_committed_files() {
        let root = tempfile::tempdir().expect("tempdir");
        let run = RunDir::create(root.path(), "crashy").expect("run");
        let frame0 = run.frame_rel_path(0, "cam0", 0);
        let result0 = run.pose_result_rel_path(0, "cam0");
        let frame1 = run.frame_rel_path(1, "cam0", 0);

        let mut journal = Journal::create(&run.journal_path()).expect("journal");
        journal
            .append(&[
                frame_event(1, 0, Some(&frame0)),
                pose_result_event(2, 0, &result0),
                checkpoint(0, 3),
            ])
            .expect("pose 0");
        // Pose 1 crashed: its event is on disk but its checkpoint is not, and the
        // last line is torn.
        journal
            .append(&[frame_event(3, 1, Some(&frame1))])
            .expect("pose 1");
        let mut f = fs::OpenOptions::new()
            .append(true)
            .open(run.journal_path())
            .expect("open");
        f.write_all(b"{\"doc\":\"checkp").expect("tear");
        drop(f);

        let kept = [touch(&run, &frame0), touch(&run, &result0)];
        touch(&run, &frame1);
        touch(&run, "frames/pose-0001/.cam0-p01.exr.tmp-999");
        touch(&run, ".manifest.json.tmp-999");
        let operator_file = touch(&run, "notes.exr");

        let storage = RecordingStorage::new();
        let report = recover(&run, &storage).expect("recover");

        assert_eq!(report.uncommitted_docs, 1);
        assert!(report.torn_bytes > 14, "{report:?}");
        assert!(!report.already_closed);
        assert_eq!(
            report.orphans_removed,
            vec![
                ".manifest.json.tmp-999".to_string(),
                "frames/pose-0001/.cam0-p01.exr.tmp-999".to_string(),
                frame1.clone(),
            ]
        );
        assert!(storage
            .ops()
            .iter()
            .all(|op| matches!(op, StorageOp::Remove(_))));
        assert_eq!(storage.ops().len(), 3);
        for path in &kept {
            assert!(path.exists(), "{} must be kept", path.display());
        }
        assert!(
            operator_file.exists(),
            "files in the run root are not ours to judge"
        );
        assert!(!run.abs(&frame1).exists());

        let contents = read_journal(&run.journal_path()).expect("reread");
        assert!(!contents.torn_tail);
        assert_eq!(contents.docs.len(), 3);

        // Recovering twice changes nothing more.
        let again = recover(&run, &RecordingStorage::new()).expect("recover again");
        assert_eq!(again.torn_bytes, 0);
        assert!(again.orphans_removed.is_empty());
    }

    #[test]
    fn recover_reports_an_already_closed_run() {
        let root = tempfile::tempdir().expect("tempdir");
        let run = RunDir::create(root.path(), "closed").expect("run");
        let mut journal = Journal::create(&run.journal_path()).expect("journal");
        journal
            .append(&[
                checkpoint(0, 1),
                stop(ExitStatus::Done, 1, "2026-01-01T00:00:00.000Z"),
            ])
            .expect("append");
        let report = recover(&run, &RealStorage).expect("recover");
        assert!(report.already_closed);
        assert_eq!(report.uncommitted_docs, 0);
    }
}
