//! Logs go to the console and, once a run folder exists, to its `vilcap.log` too.

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::{Mutex, OnceLock};
use tracing_subscriber::EnvFilter;

fn run_log() -> &'static Mutex<Option<File>> {
    static LOG: OnceLock<Mutex<Option<File>>> = OnceLock::new();
    LOG.get_or_init(|| Mutex::new(None))
}

struct Tee;

impl Write for Tee {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if let Ok(mut guard) = run_log().lock() {
            if let Some(f) = guard.as_mut() {
                // A log line that cannot be written must not end the capture.
                let _ = f.write_all(buf);
            }
        }
        std::io::stderr().write_all(buf)?;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        std::io::stderr().flush()
    }
}

pub fn init(verbose: bool, quiet: bool) {
    let default = if verbose { "vilcap=debug,info" } else if quiet { "warn" } else { "info" };
    let filter = EnvFilter::try_from_env("VILCAP_LOG").unwrap_or_else(|_| EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(false)
        .with_target(false)
        .with_writer(|| Tee)
        .try_init();
}

/// From now on, also log into `path` (appending: a resumed run keeps one log).
pub fn also_to(path: &Path) {
    match File::options().create(true).append(true).open(path) {
        Ok(f) => {
            if let Ok(mut guard) = run_log().lock() {
                *guard = Some(f);
            }
        }
        Err(e) => tracing::error!("cannot log to {}: {e}", path.display()),
    }
}
