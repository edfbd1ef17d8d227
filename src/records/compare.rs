//! The determinism check: what must be identical between an uninterrupted run and
//! one that was interrupted and resumed. Per the contract in `documents.rs`, that is
//! every committed document except interruptions, latency measurements and the stops
//! of earlier sessions,
//! with timestamps and process identity removed.

use super::documents::Document;
use super::error::{RecordsError, RecordsResult};
use super::journal::read_journal;
use super::run_dir::RunDir;
use serde_json::Value;

/// Keys that legitimately differ between runs of one plan.
const VOLATILE_KEYS: &[&str] = &["timestamps", "wall_utc", "run_id", "pid"];

pub fn comparable_records(run: &RunDir) -> RecordsResult<Vec<Value>> {
    let path = run.journal_path();
    let contents = read_journal(&path)?;
    comparable_documents(contents.committed()).map_err(|e| RecordsError::Json {
        path,
        reason: e.to_string(),
    })
}

/// The comparable form of a document sequence (see the module comment).
pub fn comparable_documents(docs: &[Document]) -> serde_json::Result<Vec<Value>> {
    // Only the final stop says how the run as a whole ended; earlier ones close
    // sessions that a resumed run had and an uninterrupted one did not.
    let last_stop = docs.iter().rposition(|d| matches!(d, Document::Stop(_)));
    let mut out = Vec::with_capacity(docs.len());
    for (index, doc) in docs.iter().enumerate() {
        let keep = match doc {
            Document::Interruption(_) | Document::Latency(_) => false,
            Document::Stop(_) => Some(index) == last_stop,
            _ => true,
        };
        if keep {
            let mut value = serde_json::to_value(doc)?;
            strip_volatile(&mut value);
            out.push(value);
        }
    }
    Ok(out)
}

fn strip_volatile(value: &mut Value) {
    match value {
        Value::Object(map) => {
            map.retain(|key, _| !VOLATILE_KEYS.contains(&key.as_str()));
            map.values_mut().for_each(strip_volatile);
        }
        Value::Array(items) => items.iter_mut().for_each(strip_volatile),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::documents::{EventTimestamps, ExitStatus, InterruptionKind};
    use crate::records::journal::Journal;
    use crate::records::test_docs::{checkpoint, frame_event, interruption, stop};
    use vilcap_api::ClockTime;

    /// The same event, as a resumed session would stamp it.
    fn restamped(mut doc: Document) -> Document {
        if let Document::Event(event) = &mut doc {
            event.timestamps = EventTimestamps {
                wall_utc: "2027-06-06T06:06:06.666Z".into(),
                device_sequence_number: Some(9_999),
                device_timestamp_secs: Some(77.0),
                clock: ClockTime { nanos: 123_456 },
            };
        }
        doc
    }

    fn write_run(root: &std::path::Path, name: &str, batches: &[Vec<Document>]) -> RunDir {
        let run = RunDir::create(root, name).expect("run");
        let mut journal = Journal::create(&run.journal_path()).expect("journal");
        for batch in batches {
            journal.append(batch).expect("append");
        }
        run
    }

    #[test]
    fn interrupted_and_resumed_run_compares_equal_to_uninterrupted() {
        let root = tempfile::tempdir().expect("tempdir");
        let straight = write_run(
            root.path(),
            "straight",
            &[
                vec![frame_event(1, 0, None), checkpoint(0, 2)],
                vec![frame_event(2, 1, None), checkpoint(1, 3)],
                vec![stop(ExitStatus::Done, 2, "2026-01-01T00:00:09.000Z")],
            ],
        );
        let resumed = write_run(
            root.path(),
            "resumed",
            &[
                vec![interruption(InterruptionKind::SessionStart)],
                vec![frame_event(1, 0, None), checkpoint(0, 2)],
                vec![interruption(InterruptionKind::Pause)],
                vec![stop(ExitStatus::Paused, 1, "2026-01-01T00:00:05.000Z")],
                vec![interruption(InterruptionKind::SessionStart)],
                vec![restamped(frame_event(2, 1, None)), checkpoint(1, 3)],
                vec![stop(ExitStatus::Done, 2, "2027-01-01T00:00:00.000Z")],
                // An uncommitted event after the end is not part of the record.
                vec![frame_event(3, 2, None)],
            ],
        );
        let a = comparable_records(&straight).expect("straight");
        let b = comparable_records(&resumed).expect("resumed");
        assert_eq!(a.len(), 5);
        assert_eq!(a, b);
    }

    #[test]
    fn a_real_difference_is_still_seen() {
        let a = comparable_documents(&[frame_event(1, 0, None), checkpoint(0, 2)]).expect("a");
        let b = comparable_documents(&[frame_event(1, 0, None), checkpoint(0, 3)]).expect("b");
        assert_ne!(a, b);
        let c = comparable_documents(&[stop(ExitStatus::Done, 1, "x")]).expect("c");
        let d = comparable_documents(&[stop(ExitStatus::Stopped, 1, "y")]).expect("d");
        assert_ne!(c, d);
    }

    #[test]
    fn volatile_keys_are_removed_at_any_depth() {
        let values = comparable_documents(&[frame_event(1, 0, None)]).expect("values");
        let text = serde_json::to_string(&values).expect("text");
        for key in VOLATILE_KEYS {
            assert!(
                !text.contains(&format!("\"{key}\"")),
                "{key} left in {text}"
            );
        }
        assert!(text.contains("\"seq_num\":1"), "{text}");

        let mut nested = serde_json::json!({"a": [{"pid": 1, "b": {"run_id": "x", "c": 2}}]});
        strip_volatile(&mut nested);
        assert_eq!(nested, serde_json::json!({"a": [{"b": {"c": 2}}]}));
    }
}
