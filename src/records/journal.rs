//! The append-only JSON-lines journal of a run's `Document`s.
//!
//! One `append` call is one batch (a pose's events plus its checkpoint). A crash can
//! leave a torn last line or a batch without its checkpoint; readers tolerate both,
//! and `truncate_uncommitted` cuts the file back to the last commit boundary so the
//! pose is redone on resume. Damage anywhere but the tail is an error: we never
//! guess around it.

use super::documents::Document;
use super::error::{IoContext, RecordsError, RecordsResult};
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An open journal, positioned for appending.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
}

impl Journal {
    /// Create a new, empty journal; an existing file is never reused.
    pub fn create(path: &Path) -> RecordsResult<Journal> {
        let file = match OpenOptions::new().append(true).create_new(true).open(path) {
            Ok(f) => f,
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                return Err(RecordsError::Exists {
                    path: path.to_path_buf(),
                })
            }
            Err(e) => return Err(RecordsError::io(path, "create journal", e)),
        };
        file.sync_all().ctx(path, "fsync journal")?;
        // The new directory entry is only durable once the directory is synced.
        let dir = parent_dir(path);
        File::open(dir)
            .and_then(|d| d.sync_all())
            .ctx(dir, "fsync directory")?;
        Ok(Journal {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Open an existing journal for appending (after `truncate_uncommitted`, on resume).
    pub fn open_append(path: &Path) -> RecordsResult<Journal> {
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .ctx(path, "open journal for appending")?;
        Ok(Journal {
            path: path.to_path_buf(),
            file,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append `docs` as one batch, one JSON line each, and make it durable.
    pub fn append(&mut self, docs: &[Document]) -> RecordsResult<()> {
        if docs.is_empty() {
            return Ok(());
        }
        let buffer = encode_lines(docs).map_err(|e| RecordsError::Json {
            path: self.path.clone(),
            reason: format!("cannot serialise document: {e}"),
        })?;
        // Two writes with a crash point between them, so tests can produce the torn
        // tail that a power cut mid-write would leave.
        let (first, rest) = buffer.split_at(buffer.len() / 2);
        self.file.write_all(first).ctx(&self.path, "append to")?;
        crate::crash::point("journal.mid-append");
        self.file.write_all(rest).ctx(&self.path, "append to")?;
        self.file.sync_data().ctx(&self.path, "fsync")?;
        Ok(())
    }
}

fn encode_lines(docs: &[Document]) -> serde_json::Result<Vec<u8>> {
    let mut buffer = Vec::new();
    for doc in docs {
        serde_json::to_writer(&mut buffer, doc)?;
        buffer.push(b'\n');
    }
    Ok(buffer)
}

pub(crate) fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// What a journal holds, and where its committed part ends.
#[derive(Debug, Clone, PartialEq)]
pub struct JournalContents {
    /// Every whole, parseable document, including an uncommitted batch at the end.
    pub docs: Vec<Document>,
    /// `docs[..committed_docs]` ends with a commit boundary (or is empty).
    pub committed_docs: usize,
    pub committed_len_bytes: u64,
    pub total_len_bytes: u64,
    /// The last line was cut short or does not parse (a crash mid-append).
    pub torn_tail: bool,
}

impl JournalContents {
    pub fn committed(&self) -> &[Document] {
        &self.docs[..self.committed_docs]
    }
}

pub fn read_journal(path: &Path) -> RecordsResult<JournalContents> {
    let bytes = std::fs::read(path).ctx(path, "read journal")?;
    parse_journal(path, &bytes)
}

fn parse_journal(path: &Path, bytes: &[u8]) -> RecordsResult<JournalContents> {
    let mut contents = JournalContents {
        docs: Vec::new(),
        committed_docs: 0,
        committed_len_bytes: 0,
        total_len_bytes: bytes.len() as u64,
        torn_tail: false,
    };
    let mut offset_bytes = 0usize;
    let mut line_number = 0usize;
    while offset_bytes < bytes.len() {
        line_number += 1;
        let rest = &bytes[offset_bytes..];
        let (line, terminated) = match rest.iter().position(|&b| b == b'\n') {
            Some(end) => (&rest[..end], true),
            None => (rest, false),
        };
        let line_end = offset_bytes + line.len() + usize::from(terminated);
        let is_last = line_end >= bytes.len();
        if !terminated {
            // Only the last line can lack its newline.
            contents.torn_tail = true;
            break;
        }
        match serde_json::from_slice::<Document>(line) {
            Ok(doc) => {
                let boundary = doc.is_commit_boundary();
                contents.docs.push(doc);
                if boundary {
                    contents.committed_docs = contents.docs.len();
                    contents.committed_len_bytes = line_end as u64;
                }
            }
            Err(_) if is_last => {
                contents.torn_tail = true;
                break;
            }
            Err(e) => {
                return Err(RecordsError::Corrupt {
                    path: path.to_path_buf(),
                    line: line_number,
                    reason: e.to_string(),
                })
            }
        }
        offset_bytes = line_end;
    }
    Ok(contents)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TruncateReport {
    /// Bytes cut off the end: the torn line plus any uncommitted whole documents.
    pub torn_bytes: u64,
    /// Whole documents dropped because no commit boundary followed them.
    pub uncommitted_docs: usize,
}

/// Cut the journal back to its last commit boundary and make that durable.
pub fn truncate_uncommitted(path: &Path) -> RecordsResult<TruncateReport> {
    let contents = read_journal(path)?;
    let report = TruncateReport {
        torn_bytes: contents.total_len_bytes - contents.committed_len_bytes,
        uncommitted_docs: contents.docs.len() - contents.committed_docs,
    };
    if report.torn_bytes == 0 {
        return Ok(report);
    }
    let file = OpenOptions::new()
        .write(true)
        .open(path)
        .ctx(path, "open journal for truncation")?;
    file.set_len(contents.committed_len_bytes)
        .ctx(path, "truncate")?;
    file.sync_all().ctx(path, "fsync")?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::test_docs::{checkpoint, frame_event, interruption};
    use std::fs;

    fn journal_in(dir: &tempfile::TempDir) -> PathBuf {
        dir.path().join("journal.jsonl")
    }

    #[test]
    fn round_trip_keeps_every_document_in_order() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = journal_in(&dir);
        let batch1 = vec![frame_event(1, 0, None), checkpoint(0, 2)];
        let batch2 = vec![frame_event(2, 1, None), checkpoint(1, 3)];
        {
            let mut journal = Journal::create(&path).expect("create");
            journal.append(&batch1).expect("append 1");
        }
        let mut journal = Journal::open_append(&path).expect("reopen");
        journal.append(&batch2).expect("append 2");

        let contents = read_journal(&path).expect("read");
        let all: Vec<_> = batch1.into_iter().chain(batch2).collect();
        assert_eq!(contents.docs, all);
        assert_eq!(contents.committed_docs, 4);
        assert_eq!(contents.committed_len_bytes, contents.total_len_bytes);
        assert!(!contents.torn_tail);
    }

    #[test]
    fn create_refuses_an_existing_journal() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = journal_in(&dir);
        Journal::create(&path).expect("first create");
        let err = Journal::create(&path).expect_err("second create must fail");
        assert!(matches!(err, RecordsError::Exists { .. }), "{err}");
    }

    #[test]
    fn torn_last_line_is_detected_and_truncated() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = journal_in(&dir);
        let mut journal = Journal::create(&path).expect("create");
        journal
            .append(&[frame_event(1, 0, None), checkpoint(0, 2)])
            .expect("append");
        let good_len = fs::metadata(&path).expect("meta").len();
        let mut f = OpenOptions::new().append(true).open(&path).expect("open");
        let torn: &[u8] = b"{\"doc\":\"event\",\"str";
        f.write_all(torn).expect("tear");
        drop(f);

        let contents = read_journal(&path).expect("torn tail is not an error");
        assert!(contents.torn_tail);
        assert_eq!(contents.docs.len(), 2);
        assert_eq!(contents.committed_len_bytes, good_len);

        let report = truncate_uncommitted(&path).expect("truncate");
        assert_eq!(report.torn_bytes, torn.len() as u64);
        assert_eq!(report.uncommitted_docs, 0);
        assert_eq!(fs::metadata(&path).expect("meta").len(), good_len);
        assert!(!read_journal(&path).expect("reread").torn_tail);
    }

    #[test]
    fn terminated_but_unparseable_last_line_is_a_torn_tail() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = journal_in(&dir);
        let mut journal = Journal::create(&path).expect("create");
        journal.append(&[checkpoint(0, 1)]).expect("append");
        let mut f = OpenOptions::new().append(true).open(&path).expect("open");
        f.write_all(b"\0\0\0\n").expect("garbage");
        drop(f);
        let contents = read_journal(&path).expect("read");
        assert!(contents.torn_tail);
        assert_eq!(contents.docs.len(), 1);
    }

    #[test]
    fn event_batch_without_checkpoint_is_dropped_by_truncation() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = journal_in(&dir);
        let mut journal = Journal::create(&path).expect("create");
        journal
            .append(&[frame_event(1, 0, None), checkpoint(0, 2)])
            .expect("committed pose");
        let committed_len = fs::metadata(&path).expect("meta").len();
        // A crash between the events and the checkpoint: write events alone.
        journal
            .append(&[frame_event(2, 1, None), frame_event(3, 1, None)])
            .expect("uncommitted events");

        let contents = read_journal(&path).expect("read");
        assert_eq!(contents.docs.len(), 4);
        assert_eq!(contents.committed_docs, 2);
        assert!(!contents.torn_tail);

        let report = truncate_uncommitted(&path).expect("truncate");
        assert_eq!(report.uncommitted_docs, 2);
        assert_eq!(report.torn_bytes, contents.total_len_bytes - committed_len);
        let after = read_journal(&path).expect("reread");
        assert_eq!(after.docs, vec![frame_event(1, 0, None), checkpoint(0, 2)]);
    }

    #[test]
    fn corruption_in_the_middle_names_the_line() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = journal_in(&dir);
        let mut journal = Journal::create(&path).expect("create");
        journal.append(&[checkpoint(0, 1)]).expect("append");
        let mut f = OpenOptions::new().append(true).open(&path).expect("open");
        f.write_all(b"not json\n").expect("corrupt");
        drop(f);
        journal
            .append(&[interruption(crate::records::InterruptionKind::Pause)])
            .expect("append after");

        match read_journal(&path) {
            Err(RecordsError::Corrupt { line, path: p, .. }) => {
                assert_eq!(line, 2);
                assert_eq!(p, path);
            }
            other => panic!("expected Corrupt at line 2, got {other:?}"),
        }
    }

    #[test]
    fn empty_journal_reads_as_empty() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = journal_in(&dir);
        Journal::create(&path).expect("create");
        let contents = read_journal(&path).expect("read");
        assert!(contents.docs.is_empty());
        assert_eq!(contents.total_len_bytes, 0);
        assert!(!contents.torn_tail);
    }
}
