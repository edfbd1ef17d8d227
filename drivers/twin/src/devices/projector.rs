//! The twin's projector: any projector (the plain simulator, or the headless wgpu output
//! whose real code then runs) wrapped so that what it shows lands on the twin's screen
//! when it becomes visible. The wrapped projector owns the latency (about two refreshes)
//! and reports the flip; the screen follows that report unless a "late" fault holds the
//! previous pattern on the screen for longer.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;
use vilcap_api::{DeviceInfo, DeviceResult, Lifecycle, Presentation, Projector, ProjectorFrame, ProjectorRead};

use super::screen_timeline::ScreenTimeline;

#[derive(Clone, Default)]
pub struct TwinProjectorHandle {
    late_frames: Arc<AtomicU32>,
    late_by_nanos: Arc<AtomicU64>,
    shown: Arc<AtomicU64>,
}

impl TwinProjectorHandle {
    /// The next `count` frames reach the screen `late_by_secs` after the projector
    /// reports them presented (a late frame: a camera exposing in between still sees
    /// the previous pattern).
    pub fn make_next_frames_late(&self, count: u32, late_by_secs: f64) {
        self.late_by_nanos.store(vilcap_api::clock::secs_to_nanos(late_by_secs), Ordering::SeqCst);
        self.late_frames.store(count, Ordering::SeqCst);
    }
    /// Frames (and blanks) shown so far.
    pub fn frames_shown(&self) -> u64 {
        self.shown.load(Ordering::SeqCst)
    }
    fn take_lateness_nanos(&self) -> u64 {
        let took = self.late_frames.fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| n.checked_sub(1));
        match took {
            Ok(_) => self.late_by_nanos.load(Ordering::SeqCst),
            Err(_) => 0,
        }
    }
}

pub struct TwinProjector<P: Projector> {
    inner: P,
    screen: ScreenTimeline,
    handle: TwinProjectorHandle,
}

impl<P: Projector> TwinProjector<P> {
    pub fn new(inner: P, screen: ScreenTimeline) -> Self {
        TwinProjector { inner, screen, handle: TwinProjectorHandle::default() }
    }
    pub fn handle(&self) -> TwinProjectorHandle {
        self.handle.clone()
    }
    pub fn inner(&self) -> &P {
        &self.inner
    }

    fn record(&self, presented: &Presentation, frame: Option<Arc<ProjectorFrame>>) {
        let late = self.handle.take_lateness_nanos();
        let visible_from = vilcap_api::ClockTime { nanos: presented.presented_at.nanos.saturating_add(late) };
        self.screen.show(visible_from, frame);
        self.handle.shown.fetch_add(1, Ordering::SeqCst);
    }
}

impl<P: Projector> Lifecycle for TwinProjector<P> {
    fn info(&self) -> DeviceInfo {
        let mut info = self.inner.info();
        info.driver = format!("twin({})", info.driver);
        info
    }
    fn on_configure(&mut self) -> DeviceResult<()> {
        self.inner.on_configure()
    }
    fn on_activate(&mut self) -> DeviceResult<()> {
        self.inner.on_activate()
    }
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        self.inner.on_deactivate()?;
        // An inactive projector shows nothing: only its black light reaches the screen.
        if let Some(p) = self.inner.last_presentation() {
            self.screen.show(p.presented_at, None);
        }
        Ok(())
    }
    fn on_finalize(&mut self) -> DeviceResult<()> {
        self.inner.on_finalize()
    }
}

impl<P: Projector> ProjectorRead for TwinProjector<P> {
    fn resolution(&self) -> (u32, u32) {
        self.inner.resolution()
    }
    fn refresh_hz(&self) -> f64 {
        self.inner.refresh_hz()
    }
    fn last_presentation(&self) -> Option<Presentation> {
        self.inner.last_presentation()
    }
    fn is_blank(&self) -> bool {
        self.inner.is_blank()
    }
}

impl<P: Projector> Projector for TwinProjector<P> {
    fn show(&mut self, frame: &ProjectorFrame) -> DeviceResult<Presentation> {
        let presented = self.inner.show(frame)?;
        self.record(&presented, Some(Arc::new(frame.clone())));
        Ok(presented)
    }
    fn blank(&mut self) -> DeviceResult<Presentation> {
        let presented = self.inner.blank()?;
        self.record(&presented, None);
        Ok(presented)
    }
}

/// The engine's tests make frames late on whichever simulator a dry run uses.
impl vilcap_api::SimProjectorControl for TwinProjectorHandle {
    fn make_next_frames_late(&self, count: u32, late_by_secs: f64) {
        TwinProjectorHandle::make_next_frames_late(self, count, late_by_secs)
    }
}
