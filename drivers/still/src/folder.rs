//! A folder a tethered camera writes into, watched by polling (portable, and a network
//! share gives no change events anyway).
//!
//! Files are delivered one at a time in the order they were first seen (several found in
//! one look: by name). A file is taken only when it is complete:
//! 1. its size and modification time have stayed the same for `settle_secs`, and
//! 2. it decodes: every directory, EXIF IFD and strip inside the file, a JPEG's
//!    end-of-image marker present, the pixels decoded.
//!
//! Until then it stays at the head of the queue and later files wait behind it: order is
//! what matches files to plan steps, so a file is never skipped silently. If the timeout
//! passes with the head still incomplete, [`StillError::Incomplete`] names it and why; it
//! stays queued (a later call may find it finished) until [`StillFolder::skip`] gives up
//! on it. A file that is complete but refused (JPEG in a multiplexed use, missing EXIF)
//! is returned as that error once and dropped from the queue.

use crate::error::StillError;
use crate::listing::{default_extensions, list_stills};
use crate::load::{read, still_from_bytes, FrameTiming, LoadOptions, StillFrame};
use std::collections::{HashSet, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};
use vilcap_api::{Clock, ClockTime, WallClock};

#[derive(Debug, Clone, PartialEq)]
pub struct WatchOptions {
    pub load: LoadOptions,
    /// How often the folder is listed while waiting.
    pub poll_interval_secs: f64,
    /// How long a file's size and modification time must stay unchanged before it is read.
    pub settle_secs: f64,
    /// Whether files already in the folder when watching starts are delivered (an import
    /// in progress) or ignored (the previous session's shots).
    pub include_existing: bool,
    /// File extensions taken, compared without regard to case.
    pub extensions: Vec<String>,
}

impl Default for WatchOptions {
    fn default() -> Self {
        WatchOptions {
            load: LoadOptions::default(),
            poll_interval_secs: 0.05,
            settle_secs: 0.25,
            include_existing: false,
            extensions: default_extensions(),
        }
    }
}

#[derive(Debug)]
struct Pending {
    path: PathBuf,
    len: u64,
    modified: Option<SystemTime>,
    /// Not read before this instant (settling, or waiting to retry a failed read).
    next_try: Instant,
    /// Why it has not been taken yet, for the error at the timeout.
    problem: String,
}

pub struct StillFolder {
    dir: PathBuf,
    options: WatchOptions,
    clock: Arc<dyn Clock>,
    /// Every file ever queued, delivered, refused or ignored: never offered twice.
    known: HashSet<PathBuf>,
    queue: VecDeque<Pending>,
    delivered: u64,
}

impl std::fmt::Debug for StillFolder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StillFolder")
            .field("dir", &self.dir)
            .field("options", &self.options)
            .field("pending", &self.pending())
            .field("delivered", &self.delivered)
            .finish()
    }
}

impl StillFolder {
    /// Watches `dir` with frame times on a wall clock started now.
    pub fn watch(dir: impl AsRef<Path>, options: WatchOptions) -> Result<Self, StillError> {
        Self::watch_with_clock(dir, options, Arc::new(WallClock::new()))
    }

    /// Watches `dir`, stamping frames with times on `clock` (the engine's).
    pub fn watch_with_clock(dir: impl AsRef<Path>, options: WatchOptions, clock: Arc<dyn Clock>) -> Result<Self, StillError> {
        let dir = dir.as_ref().to_path_buf();
        let mut folder = StillFolder { dir, options, clock, known: HashSet::new(), queue: VecDeque::new(), delivered: 0 };
        if folder.options.include_existing {
            folder.scan()?;
        } else {
            for path in folder.list()? {
                folder.known.insert(path);
            }
        }
        Ok(folder)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn options_mut(&mut self) -> &mut WatchOptions {
        &mut self.options
    }

    /// Files seen and not yet delivered or refused, head first.
    pub fn pending(&self) -> Vec<PathBuf> {
        self.queue.iter().map(|p| p.path.clone()).collect()
    }

    /// Frames delivered so far.
    pub fn delivered(&self) -> u64 {
        self.delivered
    }

    /// Gives up on a queued file (after an `Incomplete` that will not resolve); whether it was queued.
    pub fn skip(&mut self, path: &Path) -> bool {
        let before = self.queue.len();
        self.queue.retain(|p| p.path != path);
        self.queue.len() != before
    }

    /// The next complete file, waiting up to `timeout_secs` of real time. The frame's
    /// `exposure_start` is when this call began: a file says nothing of when, on the
    /// engine's clock, it was exposed.
    pub fn next_frame(&mut self, timeout_secs: f64) -> Result<StillFrame, StillError> {
        let start = self.clock.now();
        self.next_frame_since(start, timeout_secs)
    }

    pub(crate) fn next_frame_since(&mut self, exposure_start: ClockTime, timeout_secs: f64) -> Result<StillFrame, StillError> {
        // An infinite timeout waits a day; a NaN one looks once.
        let timeout = duration(if timeout_secs == f64::INFINITY { 86_400.0 } else { timeout_secs }, 0.0, 0.0, 86_400.0);
        let began = Instant::now();
        let deadline = began + timeout;
        loop {
            self.scan()?;
            if let Some(result) = self.try_head(exposure_start) {
                return result;
            }
            let now = Instant::now();
            if now >= deadline {
                let waited_secs = now.duration_since(began).as_secs_f64();
                return Err(match self.queue.front() {
                    Some(head) => StillError::Incomplete { path: head.path.clone(), reason: head.problem.clone(), waited_secs: Some(waited_secs) },
                    None => StillError::Timeout { dir: self.dir.clone(), waited_secs },
                });
            }
            let poll = duration(self.options.poll_interval_secs, 0.05, 0.001, 10.0);
            std::thread::sleep(poll.min(deadline - now));
        }
    }

    /// Looks at the head of the queue once: `Some` when it was delivered or refused.
    fn try_head(&mut self, exposure_start: ClockTime) -> Option<Result<StillFrame, StillError>> {
        let settle = self.settle();
        loop {
            let now = Instant::now();
            let head = self.queue.front_mut()?;
            let meta = match std::fs::metadata(&head.path) {
                Ok(m) => m,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    // Gone (renamed by its writer, or deleted): forget it, so that the
                    // same name written again is a new file.
                    let gone = self.queue.pop_front().map(|p| p.path);
                    if let Some(p) = gone {
                        self.known.remove(&p);
                    }
                    continue;
                }
                Err(e) => {
                    head.problem = format!("cannot read its metadata: {e}");
                    return None;
                }
            };
            let (len, modified) = (meta.len(), meta.modified().ok());
            if len != head.len || modified != head.modified {
                head.problem = format!("its size is still changing ({} then {} bytes)", head.len, len);
                head.len = len;
                head.modified = modified;
                head.next_try = now + settle;
                return None;
            }
            if now < head.next_try {
                return None;
            }
            let path = head.path.clone();
            let timing = FrameTiming { sequence_number: self.delivered + 1, exposure_start, received: ClockTime::ZERO };
            let loaded = read(&path).and_then(|bytes| still_from_bytes(&path, &bytes, &self.options.load, timing));
            return match loaded {
                Ok(mut still) => {
                    self.queue.pop_front();
                    self.delivered += 1;
                    still.frame.meta.received = self.clock.now();
                    Some(Ok(still))
                }
                Err(e) if e.may_be_incomplete() => {
                    let head = self.queue.front_mut()?;
                    head.problem = describe(&e);
                    head.next_try = now + settle;
                    None
                }
                Err(e) => {
                    self.queue.pop_front();
                    Some(Err(e))
                }
            };
        }
    }

    /// Queues files not seen before, by name within one look.
    fn scan(&mut self) -> Result<(), StillError> {
        let settle = self.settle();
        let now = Instant::now();
        for path in self.list()? {
            if !self.known.insert(path.clone()) {
                continue;
            }
            let meta = std::fs::metadata(&path).ok();
            let modified = meta.as_ref().and_then(|m| m.modified().ok());
            // A file last modified longer than the settle time ago (an import, a copy that
            // kept its times) need not settle again; the decode still checks it is whole.
            let age = modified.and_then(|m| SystemTime::now().duration_since(m).ok());
            let next_try = if age.is_some_and(|a| a >= settle) { now } else { now + settle };
            self.queue.push_back(Pending {
                path,
                len: meta.map_or(0, |m| m.len()),
                modified,
                next_try,
                problem: format!("it has not yet stayed unchanged for {} s", self.options.settle_secs),
            });
        }
        Ok(())
    }

    fn settle(&self) -> Duration {
        duration(self.options.settle_secs, 0.25, 0.0, 3600.0)
    }

    fn list(&self) -> Result<Vec<PathBuf>, StillError> {
        list_stills(&self.dir, &self.options.extensions)
    }
}

/// Seconds as a duration within bounds; a NaN or infinite setting takes `default`.
fn duration(secs: f64, default: f64, min: f64, max: f64) -> Duration {
    Duration::from_secs_f64(if secs.is_finite() { secs.clamp(min, max) } else { default })
}

/// The reason part of an error, without the path the `Incomplete` error names anyway.
fn describe(e: &StillError) -> String {
    match e {
        StillError::Incomplete { reason, .. } => reason.clone(),
        StillError::Undecodable { field, reason, .. } => format!("{field} does not decode: {reason}"),
        StillError::Io { message, .. } => format!("cannot read: {message}"),
        other => other.to_string(),
    }
}
