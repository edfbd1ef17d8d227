//! Blanking on panic.
//!
//! Two layers, because neither covers every case alone:
//! - `Drop` of the projector blanks before the window goes away. It runs on normal drop
//!   and while a panic unwinds through the owner, but not under `panic = "abort"`, nor
//!   when another thread panics while the owner lives on (e.g. the thread that would
//!   have sent the next frame).
//! - A panic hook, installed once and chained to the hook that was there before, blanks
//!   every live window projector when any thread starts to panic: before unwinding, so
//!   also under abort. It only `try_lock`s each output: one busy presenting (perhaps the
//!   panicking call itself) is skipped rather than deadlocked on, and is blanked by its
//!   `Drop` as the panic unwinds.

use super::output::WindowOutput;
use std::sync::{Mutex, Once, Weak};

static LIVE: Mutex<Vec<Weak<Mutex<WindowOutput>>>> = Mutex::new(Vec::new());
static HOOK: Once = Once::new();

/// Blank this output on any panic in the process, for as long as it lives.
pub(crate) fn register(output: Weak<Mutex<WindowOutput>>) {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            blank_all();
            previous(info);
        }));
    });
    let mut live = LIVE.lock().unwrap_or_else(|p| p.into_inner());
    live.retain(|w| w.strong_count() > 0);
    live.push(output);
}

fn blank_all() {
    let Ok(live) = LIVE.try_lock() else { return };
    for output in live.iter().filter_map(Weak::upgrade) {
        if let Ok(mut output) = output.try_lock() {
            // Nothing to report to: the panic's own message follows.
            let _ = output.blank();
        }
    }
}
