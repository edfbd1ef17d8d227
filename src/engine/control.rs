//! Requests that reach a running engine: from Ctrl-C (in-process), from
//! `vilcap pause|resume|stop|abort|halt RUN` in another terminal (appended to the run's
//! control file), and from tests. The engine reads them at every step boundary.

use serde::{Deserialize, Serialize};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControlAction {
    Pause,
    Resume,
    Stop,
    Abort,
    Halt,
}

impl ControlAction {
    pub fn name(self) -> &'static str {
        match self {
            ControlAction::Pause => "pause",
            ControlAction::Resume => "resume",
            ControlAction::Stop => "stop",
            ControlAction::Abort => "abort",
            ControlAction::Halt => "halt",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlRequest {
    pub action: ControlAction,
    pub reason: String,
}

impl ControlRequest {
    pub fn new(action: ControlAction, reason: impl Into<String>) -> Self {
        ControlRequest { action, reason: reason.into() }
    }
}

/// Where the engine collects requests.
pub struct ControlInbox {
    tx: mpsc::Sender<ControlRequest>,
    rx: mpsc::Receiver<ControlRequest>,
    file: Option<(PathBuf, u64)>,
}

impl Default for ControlInbox {
    fn default() -> Self {
        Self::new()
    }
}

impl ControlInbox {
    pub fn new() -> Self {
        let (tx, rx) = mpsc::channel();
        ControlInbox { tx, rx, file: None }
    }

    /// A sender for in-process sources (the Ctrl-C handler, tests).
    pub fn sender(&self) -> mpsc::Sender<ControlRequest> {
        self.tx.clone()
    }

    /// Also read requests appended to `path` from now on (older lines were meant for
    /// an earlier session).
    pub fn watch_file(&mut self, path: &Path) {
        let offset = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        self.file = Some((path.to_path_buf(), offset));
    }

    /// Every request that arrived since the last call, in arrival order per source.
    pub fn poll(&mut self) -> Vec<ControlRequest> {
        let mut out: Vec<ControlRequest> = self.rx.try_iter().collect();
        if let Some((path, offset)) = &mut self.file {
            if let Ok(mut f) = std::fs::File::open(&*path) {
                let mut text = String::new();
                if f.seek(SeekFrom::Start(*offset)).is_ok() && f.read_to_string(&mut text).is_ok() {
                    // Only whole lines: a line being written is read next time.
                    let complete = text.rfind('\n').map(|i| i + 1).unwrap_or(0);
                    for line in text[..complete].lines() {
                        match serde_json::from_str::<ControlRequest>(line) {
                            Ok(req) => out.push(req),
                            Err(e) => tracing::error!("ignoring malformed control request {line:?} in {}: {e}", path.display()),
                        }
                    }
                    *offset += complete as u64;
                }
            }
        }
        out
    }
}

/// Append a request to a run's control file (what `vilcap pause RUN` does).
pub fn send_to_file(path: &Path, request: &ControlRequest) -> std::io::Result<()> {
    let mut line = serde_json::to_string(request).map_err(std::io::Error::other)?;
    line.push('\n');
    let mut f = std::fs::OpenOptions::new().create(true).append(true).open(path)?;
    f.write_all(line.as_bytes())?;
    f.sync_data()
}
