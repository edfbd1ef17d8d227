//! What the screen showed when: the projector appends, cameras read the intervals that
//! overlap their exposure. Shared between the twin's projector and its cameras.

use std::sync::{Arc, Mutex, MutexGuard};
use vilcap_api::{ClockTime, ProjectorFrame};

/// Entries kept: far more than the frames one exposure can span, few enough that a
/// long run does not hold every pattern it ever showed.
const KEEP_ENTRIES: usize = 64;

#[derive(Debug, Clone)]
struct Entry {
    visible_from: ClockTime,
    /// `None`: blank (black light only).
    frame: Option<Arc<ProjectorFrame>>,
}

/// A part of an exposure and what the screen showed during it.
#[derive(Debug, Clone)]
pub struct ScreenInterval {
    /// Fraction of the exposure, in (0, 1]; the intervals of one exposure sum to 1.
    pub fraction: f64,
    pub frame: Option<Arc<ProjectorFrame>>,
}

#[derive(Clone, Default)]
pub struct ScreenTimeline {
    entries: Arc<Mutex<Vec<Entry>>>,
}

impl ScreenTimeline {
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, Vec<Entry>> {
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// From `visible_from` on, the screen shows `frame`. Entries stay in time order: a
    /// change stated earlier than the last one (a clock set back on resume) replaces the
    /// entries after it, since the screen cannot show two things at once.
    pub fn show(&self, visible_from: ClockTime, frame: Option<Arc<ProjectorFrame>>) {
        let mut entries = self.lock();
        while entries.last().is_some_and(|e| e.visible_from > visible_from) {
            entries.pop();
        }
        entries.push(Entry { visible_from, frame });
        if entries.len() > KEEP_ENTRIES {
            let excess = entries.len() - KEEP_ENTRIES;
            entries.drain(..excess);
        }
    }

    /// What the screen showed over `[start, start + duration_secs]`, by fraction of the
    /// time. Before the first entry the screen was blank. A zero-length exposure sees
    /// what is on the screen at `start`.
    pub fn during(&self, start: ClockTime, duration_secs: f64) -> Vec<ScreenInterval> {
        let entries = self.lock();
        let end = start.plus_secs(duration_secs);
        let at = |t: ClockTime| entries.iter().rev().find(|e| e.visible_from <= t).and_then(|e| e.frame.clone());
        if end.nanos <= start.nanos {
            return vec![ScreenInterval { fraction: 1.0, frame: at(start) }];
        }
        let total = (end.nanos - start.nanos) as f64;
        let mut cuts = vec![start];
        cuts.extend(entries.iter().map(|e| e.visible_from).filter(|t| *t > start && *t < end));
        cuts.push(end);
        let mut out: Vec<ScreenInterval> = Vec::new();
        for pair in cuts.windows(2) {
            let fraction = (pair[1].nanos - pair[0].nanos) as f64 / total;
            if fraction <= 0.0 {
                continue;
            }
            let frame = at(pair[0]);
            match out.last_mut() {
                Some(last) if same(&last.frame, &frame) => last.fraction += fraction,
                _ => out.push(ScreenInterval { fraction, frame }),
            }
        }
        out
    }
}

fn same(a: &Option<Arc<ProjectorFrame>>, b: &Option<Arc<ProjectorFrame>>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => Arc::ptr_eq(a, b),
        _ => false,
    }
}
