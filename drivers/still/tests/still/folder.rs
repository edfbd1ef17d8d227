//! A watched folder: files taken only when complete, in order, refusals once.
//!
//! Real time is involved (the folder is polled): expected successes wait up to 10 s and
//! return as soon as the file is taken; expected timeouts use files that cannot become
//! complete during the wait, so no test depends on a race.

use crate::support::*;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use vilcap_still::fixtures::{cut_short, fixture_samples, jpeg_bytes, tiff_bytes};
use vilcap_still::{StillError, StillFolder, WatchOptions};

const PATIENT_SECS: f64 = 10.0;

#[test]
fn a_new_complete_file_is_delivered_and_old_ones_are_ignored() {
    let dir = tempdir();
    put(dir.path(), "old.dng", &step_shot(1.0 / 250.0, 0));
    let mut folder = StillFolder::watch(dir.path(), quick_watch(multiplexed())).unwrap();
    let f = step_shot(1.0 / 125.0, 1);
    let path = put(dir.path(), "new.dng", &f);
    let still = folder.next_frame(PATIENT_SECS).unwrap();
    assert_eq!(still.path, path);
    assert_eq!(still.exif.exposure_secs, 1.0 / 125.0);
    assert_eq!(still.frame.samples, fixture_samples(&f));
    assert_eq!(still.frame.meta.sequence_number, 1);
    assert!(still.frame.meta.received >= still.frame.meta.exposure_start);
    // Nothing else: the old file was there before watching began.
    match folder.next_frame(0.2).unwrap_err() {
        StillError::Timeout { dir: d, waited_secs } => {
            assert_eq!(d, dir.path());
            assert!(waited_secs >= 0.2);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn existing_files_are_delivered_in_name_order_when_asked_for() {
    let dir = tempdir();
    put(dir.path(), "IMG_0002.dng", &step_shot(1.0 / 125.0, 2));
    put(dir.path(), "IMG_0001.dng", &step_shot(1.0 / 250.0, 1));
    put_bytes(dir.path(), "IMG_0001.xmp", b"<x:xmpmeta/>");
    let options = WatchOptions { include_existing: true, ..quick_watch(multiplexed()) };
    let mut folder = StillFolder::watch(dir.path(), options).unwrap();
    let a = folder.next_frame(PATIENT_SECS).unwrap();
    let b = folder.next_frame(PATIENT_SECS).unwrap();
    assert!(a.path.ends_with("IMG_0001.dng"), "{}", a.path.display());
    assert!(b.path.ends_with("IMG_0002.dng"), "{}", b.path.display());
    assert_eq!((a.frame.meta.sequence_number, b.frame.meta.sequence_number), (1, 2));
    assert!(folder.next_frame(0.1).is_err(), "the sidecar is not a still");
}

#[test]
fn a_file_whose_strips_run_past_its_end_is_not_taken_until_complete() {
    let dir = tempdir();
    let mut folder = StillFolder::watch(dir.path(), quick_watch(multiplexed())).unwrap();
    let f = step_shot(1.0 / 60.0, 3);
    let full = tiff_bytes(&f).unwrap();
    let path = put_bytes(dir.path(), "IMG_0003.dng", &cut_short(&full, full.len() - 200));
    match folder.next_frame(0.5).unwrap_err() {
        StillError::Incomplete { path: p, reason, waited_secs } => {
            assert_eq!(p, path);
            assert!(reason.contains("strip 0") && reason.contains("past the end"), "{reason}");
            assert!(waited_secs.unwrap() >= 0.5);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(folder.pending(), vec![path.clone()], "an incomplete file stays queued");
    // The writer finishes; the same file is now taken, whole.
    std::fs::write(&path, &full).unwrap();
    let still = folder.next_frame(PATIENT_SECS).unwrap();
    assert_eq!(still.path, path);
    assert_eq!(still.frame.samples, fixture_samples(&f));
}

#[test]
fn a_file_whose_size_is_still_changing_is_not_taken() {
    let dir = tempdir();
    // Settling takes 0.5 s; the writer appends every 10 ms (a 50x margin).
    let options = WatchOptions { settle_secs: 0.5, ..quick_watch(multiplexed()) };
    let mut folder = StillFolder::watch(dir.path(), options).unwrap();
    let full = tiff_bytes(&step_shot(1.0 / 30.0, 4)).unwrap();
    let path = dir.path().join("IMG_0004.dng");
    let mut file = std::fs::File::create(&path).unwrap();
    file.write_all(&full[..64]).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let writer = {
        let stop = stop.clone();
        let rest = full[64..].to_vec();
        std::thread::spawn(move || {
            // Never finishes while the test waits: it trickles, then is told to stop.
            for byte in rest.iter().cycle() {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                file.write_all(&[*byte]).unwrap();
                file.flush().unwrap();
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
        })
    };
    let err = folder.next_frame(1.0).unwrap_err();
    stop.store(true, Ordering::SeqCst);
    writer.join().unwrap();
    match err {
        StillError::Incomplete { path: p, reason, .. } => {
            assert_eq!(p, path);
            assert!(reason.contains("size is still changing"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    // Finished for real: taken.
    std::fs::write(&path, &full).unwrap();
    assert_eq!(folder.next_frame(PATIENT_SECS).unwrap().exif.exposure_secs, 1.0 / 30.0);
}

#[test]
fn a_later_complete_file_waits_behind_an_incomplete_one() {
    let dir = tempdir();
    let mut folder = StillFolder::watch(dir.path(), quick_watch(multiplexed())).unwrap();
    let first = tiff_bytes(&step_shot(1.0 / 250.0, 5)).unwrap();
    let a = put_bytes(dir.path(), "IMG_0005.dng", &cut_short(&first, first.len() - 50));
    // Let the watcher see the first before the second exists, as a camera writes them.
    assert!(folder.next_frame(0.2).is_err());
    let b = put(dir.path(), "IMG_0006.dng", &step_shot(1.0 / 125.0, 6));
    let err = folder.next_frame(0.3).unwrap_err();
    assert_eq!(err.path(), a.as_path(), "order is kept: {err}");
    assert_eq!(folder.pending(), vec![a.clone(), b.clone()]);
    // Giving up on the first lets the second through.
    assert!(folder.skip(&a));
    assert_eq!(folder.next_frame(PATIENT_SECS).unwrap().path, b);
}

#[test]
fn a_refused_file_is_reported_once_and_the_next_is_delivered() {
    let dir = tempdir();
    let mut folder = StillFolder::watch(dir.path(), quick_watch(multiplexed())).unwrap();
    let jpg = put_bytes(dir.path(), "IMG_0007.jpg", &jpeg_bytes(16, 12, Some(&shot())).unwrap());
    let err = folder.next_frame(PATIENT_SECS).unwrap_err();
    assert_eq!(err.cause(), "non-linear");
    assert_eq!(err.path(), jpg.as_path());
    let dng = put(dir.path(), "IMG_0008.dng", &step_shot(1.0 / 60.0, 8));
    let still = folder.next_frame(PATIENT_SECS).unwrap();
    assert_eq!(still.path, dng);
    // A refused file is not a frame: the sequence number counts frames.
    assert_eq!(still.frame.meta.sequence_number, 1);
}

#[test]
fn a_missing_folder_is_an_error() {
    let err = StillFolder::watch("/nonexistent/tether", WatchOptions::default()).err().unwrap();
    assert_eq!(err.cause(), "io");
}
