//! Loading an SLF, and watching it while a capture rewrites it: `slf.json` is polled
//! (its modification time, size and inode; a snapshot replaces it by a rename) and,
//! when it changed, the snapshot is read again (`read_snapshot` reads the description
//! again if an atlas vanished mid-read). A read that fails — a missing or half-written
//! SLF — is reported and the last good snapshot kept.

use crate::camera::Bounds;
use crate::error::ViewerError;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime};
use vilcap_slf::format::{read_snapshot_with_quality, SlfSnapshot, VertexQuality, DESCRIPTION_FILE};

/// The folder holding `slf.json`: the one named, or a run folder's `slf/`.
pub fn slf_folder(path: &Path) -> PathBuf {
    if path.join(DESCRIPTION_FILE).exists() || !path.join("slf").is_dir() {
        path.to_path_buf()
    } else {
        path.join("slf")
    }
}

/// A snapshot as the viewer holds it.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub snapshot: Arc<SlfSnapshot>,
    /// ψ per vertex, where the file holds it (the `p` overlay shows it).
    pub quality: Option<Arc<VertexQuality>>,
    pub bounds: Bounds,
    /// Distinct for every load in this process (what the pipeline's caches key on).
    pub id: u64,
}

static LOADS: AtomicU64 = AtomicU64::new(1);

impl Loaded {
    /// A snapshot without ψ.
    pub fn new(snapshot: SlfSnapshot, folder: &Path) -> Result<Loaded, ViewerError> {
        Loaded::with_quality(snapshot, None, folder)
    }

    /// `quality`, when given, has one value per vertex of `snapshot`.
    pub fn with_quality(snapshot: SlfSnapshot, quality: Option<VertexQuality>, folder: &Path) -> Result<Loaded, ViewerError> {
        let bounds = Bounds::of(&snapshot).ok_or_else(|| ViewerError::Slf { path: folder.join(DESCRIPTION_FILE), message: "it has no vertices".into() })?;
        if let Some(q) = &quality {
            q.check(snapshot.vertex_count()).map_err(|reason| ViewerError::Slf { path: folder.join(DESCRIPTION_FILE), message: format!("quality: {reason}") })?;
        }
        Ok(Loaded { snapshot: Arc::new(snapshot), quality: quality.map(Arc::new), bounds, id: LOADS.fetch_add(1, Ordering::Relaxed) })
    }

    pub fn read(folder: &Path) -> Result<Loaded, ViewerError> {
        let (snapshot, quality) = read_snapshot_with_quality(folder).map_err(|e| ViewerError::Slf { path: folder.to_path_buf(), message: e.to_string() })?;
        Loaded::with_quality(snapshot, quality, folder)
    }
}

/// What the watcher tells the viewer.
#[derive(Debug, Clone)]
pub enum Update {
    Snapshot(Loaded),
    /// The SLF could not be read; the last good one stays shown.
    Problem(String),
}

/// `slf.json` as the file system describes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    modified: Option<SystemTime>,
    len: u64,
    inode: u64,
}

fn stamp(folder: &Path) -> std::io::Result<Stamp> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(folder.join(DESCRIPTION_FILE))?;
    Ok(Stamp { modified: m.modified().ok(), len: m.len(), inode: m.ino() })
}

/// Polls one SLF folder; [`Watcher::poll`] says what changed since the last call.
pub struct Watcher {
    folder: PathBuf,
    seen: Option<Stamp>,
    sequence: Option<u64>,
    problem: Option<String>,
}

impl Watcher {
    /// `current`: the snapshot already shown (its file is not read again unless it changes).
    pub fn new(folder: &Path, current: Option<&Loaded>) -> Watcher {
        let seen = current.and_then(|_| stamp(folder).ok());
        Watcher { folder: folder.to_path_buf(), seen, sequence: current.map(|l| l.snapshot.sequence), problem: None }
    }

    /// A new snapshot, a new problem, or nothing (unchanged, or the same problem again).
    pub fn poll(&mut self) -> Option<Update> {
        let result = match stamp(&self.folder) {
            Ok(s) if Some(s) == self.seen => return None,
            Ok(s) => Loaded::read(&self.folder).map(|l| (s, l)),
            Err(e) => Err(ViewerError::Slf { path: self.folder.join(DESCRIPTION_FILE), message: e.to_string() }),
        };
        match result {
            Ok((s, loaded)) => {
                self.seen = Some(s);
                self.problem = None;
                self.sequence = Some(loaded.snapshot.sequence);
                Some(Update::Snapshot(loaded))
            }
            Err(e) => {
                // Read again at the next poll; say so once.
                self.seen = None;
                let text = e.to_string();
                if self.problem.as_deref() == Some(text.as_str()) {
                    return None;
                }
                self.problem = Some(text.clone());
                Some(Update::Problem(text))
            }
        }
    }

    /// Poll every `interval` on a thread of its own, handing each update to `sink`
    /// until it returns false.
    pub fn spawn(mut self, interval: Duration, mut sink: impl FnMut(Update) -> bool + Send + 'static) -> std::io::Result<std::thread::JoinHandle<()>> {
        std::thread::Builder::new().name("vilcap-view-watch".into()).spawn(move || loop {
            std::thread::sleep(interval);
            if let Some(update) = self.poll() {
                if !sink(update) {
                    return;
                }
            }
        })
    }

    pub fn sequence(&self) -> Option<u64> {
        self.sequence
    }
}
