//! A projector whose output is a fullscreen window on one monitor, through winit and
//! wgpu, presented with vsync (Fifo).
//!
//! X11 only (winit's X11 backend; the window is tested under Xvfb). The window covers
//! the chosen monitor by placing and sizing itself from the monitor's geometry: bare X
//! servers have no window manager to act on a fullscreen request (which is made too).
//!
//! Drive values reach the screen unchanged: the same present pass as the headless
//! output, into a linear `Bgra8Unorm`/`Rgba8Unorm` surface; a surface that offers only
//! sRGB formats is refused ([`ProjectorError::SurfaceFormat`]).
//!
//! The window is black from configure on, and shows black again on `blank`, on
//! deactivate, before it goes away on finalize and on drop, when presenting fails, and
//! on a panic anywhere in the process (see `guard`).
//!
//! winit allows one event loop per process; all window projectors share one on a
//! thread of its own, opened on `$DISPLAY` by the first configure.

mod config;
mod event_loop;
mod guard;
mod output;

pub use config::{MonitorChoice, WindowConfig};
pub use event_loop::MonitorInfo;

use crate::error::ProjectorError;
use output::WindowOutput;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;
use vilcap_api::{
    Clock, DeviceInfo, DeviceResult, Lifecycle, LifecycleState, Presentation, PresentationSource, Projector, ProjectorFrame,
    ProjectorRead,
};
use winit::raw_window_handle::{HasWindowHandle, RawWindowHandle};

pub struct WindowProjector {
    config: WindowConfig,
    clock: Arc<dyn Clock>,
    state: LifecycleState,
    /// Shared with the display thread (redraw on expose) and the panic hook (blank).
    output: Option<Arc<Mutex<WindowOutput>>>,
    last: Option<Presentation>,
}

impl WindowProjector {
    pub fn new(config: WindowConfig, clock: Arc<dyn Clock>) -> Self {
        WindowProjector { config, clock, state: LifecycleState::Unconfigured, output: None, last: None }
    }

    pub fn state(&self) -> LifecycleState {
        self.state
    }

    /// The monitor the window covers (after configure).
    pub fn monitor(&self) -> Option<MonitorInfo> {
        self.lock().map(|o| o.monitor.clone())
    }

    /// The adapter presenting the window (after configure).
    pub fn adapter_info(&self) -> Option<wgpu::AdapterInfo> {
        self.lock().map(|o| o.gpu.adapter_info.clone())
    }

    /// The surface's format (always linear: `Bgra8Unorm` or `Rgba8Unorm`).
    pub fn surface_format(&self) -> Option<wgpu::TextureFormat> {
        self.lock().map(|o| o.format())
    }

    /// The X window id of the window (after configure), for checking it from outside.
    #[allow(clippy::unnecessary_cast)] // c_ulong is u32 on 32-bit targets
    pub fn x11_window(&self) -> Option<u64> {
        let output = self.lock()?;
        match output.window.window_handle().ok()?.as_raw() {
            RawWindowHandle::Xlib(h) => Some(h.window as u64),
            RawWindowHandle::Xcb(h) => Some(h.window.get() as u64),
            _ => None,
        }
    }

    fn lock(&self) -> Option<MutexGuard<'_, WindowOutput>> {
        // A panic while presenting poisons the lock; the output is still whole (a
        // present changes nothing of ours until it has succeeded).
        self.output.as_ref().map(|o| o.lock().unwrap_or_else(|p| p.into_inner()))
    }

    fn fail(&self, e: ProjectorError) -> vilcap_api::DeviceError {
        e.into_device_error(&self.config.name)
    }

    fn wrong_state(&self, operation: &str) -> vilcap_api::DeviceError {
        self.fail(ProjectorError::WrongState { operation: operation.into(), state: self.state.to_string() })
    }

    fn open(&self) -> Result<Arc<Mutex<WindowOutput>>, ProjectorError> {
        let thread = event_loop::display_thread()?;
        if let Some(wanted) = &self.config.display {
            if thread.display.as_deref() != Some(wanted.as_str()) {
                return Err(ProjectorError::Display(format!(
                    "field `display` asks for {wanted:?}, but this process's X display is $DISPLAY = {:?} (winit opens one per process)",
                    thread.display
                )));
            }
        }
        let timeout = Duration::from_secs_f64(self.config.gpu_timeout_secs.max(0.0));
        let opened = thread.open(self.config.monitor.clone(), &format!("vilcap projector {}", self.config.name), timeout)?;
        let window_id = opened.window.id();
        let output = Arc::new(Mutex::new(WindowOutput::new(&self.config, opened)?));
        guard::register(Arc::downgrade(&output));
        thread.watch(window_id, Arc::downgrade(&output))?;
        Ok(output)
    }

    /// Present on the output; on any failure, try to leave it black.
    fn present(&mut self, operation: &str, frame: Option<&ProjectorFrame>) -> DeviceResult<Presentation> {
        if self.state != LifecycleState::Active {
            return Err(self.wrong_state(operation));
        }
        let result = {
            let Some(mut output) = self.lock() else { return Err(self.wrong_state(operation)) };
            match frame {
                Some(frame) => match output.show(frame) {
                    // A refused frame was refused before anything was drawn: the
                    // output still shows what it showed (the compliance suite checks).
                    Err(e @ ProjectorError::BadSource(_)) => return Err(self.fail(e)),
                    Err(e) => {
                        let _ = output.blank();
                        Err(e)
                    }
                    Ok(()) => Ok(()),
                },
                None => output.blank(),
            }
        };
        result.map_err(|e| self.fail(e))?;
        // Stamped once the frame was queued for scan-out and the GPU had rendered it:
        // the earliest it can be on screen. Estimated: no flip time is reported.
        let presentation =
            Presentation { frame_code: frame.map(|f| f.frame_code), presented_at: self.clock.now(), source: PresentationSource::Estimated };
        self.last = Some(presentation);
        Ok(presentation)
    }

    /// Blank, then let the window go.
    fn close(&mut self) -> Result<(), ProjectorError> {
        let Some(output) = self.output.take() else { return Ok(()) };
        let (window, blanked) = {
            let mut inner = output.lock().unwrap_or_else(|p| p.into_inner());
            // Black through the whole swap chain: each acquire waits for an earlier
            // present to be done with its image, so by the last one black has reached
            // the screen (presentation is asynchronous) before the window goes.
            let mut blanked = Ok(());
            for _ in 0..BLANK_PRESENTS_ON_CLOSE {
                blanked = blanked.and(inner.blank());
            }
            (inner.window.clone(), blanked)
        };
        // The surface goes first, then the window (even when blanking failed).
        drop(output);
        match event_loop::display_thread() {
            Ok(thread) => thread.close(window, Duration::from_secs(1)),
            Err(_) => drop(window),
        }
        blanked
    }
}

/// Presents of black before the window closes: more than the swap chain holds.
const BLANK_PRESENTS_ON_CLOSE: usize = 3;

impl Drop for WindowProjector {
    fn drop(&mut self) {
        if let Err(e) = self.close() {
            eprintln!("vilcap-projector: {}: could not blank the window before closing it: {e}", self.config.name);
        }
    }
}

impl Lifecycle for WindowProjector {
    fn info(&self) -> DeviceInfo {
        let model = match self.lock() {
            Some(o) => {
                let (m, a) = (&o.monitor, &o.gpu.adapter_info);
                format!(
                    "fullscreen X11 window {}x{} {:?} on monitor #{} {:?} via {} ({:?}, {:?})",
                    m.size.0,
                    m.size.1,
                    o.format(),
                    m.index,
                    m.name,
                    a.name,
                    a.backend,
                    a.device_type
                )
            }
            None => format!("fullscreen X11 window on monitor {} (not opened)", self.config.monitor),
        };
        let (serial, firmware) = match self.adapter_info() {
            Some(a) => (format!("{:04x}:{:04x}", a.vendor, a.device), format!("{} {}", a.driver, a.driver_info)),
            None => (String::new(), String::new()),
        };
        DeviceInfo { name: self.config.name.clone(), driver: "wgpu-window".into(), model, serial, firmware }
    }

    fn on_configure(&mut self) -> DeviceResult<()> {
        if self.state != LifecycleState::Unconfigured {
            return Err(self.wrong_state("configure"));
        }
        let output = self.open().map_err(|e| self.fail(e))?;
        self.output = Some(output);
        self.state = LifecycleState::Inactive;
        Ok(())
    }

    fn on_activate(&mut self) -> DeviceResult<()> {
        if self.state != LifecycleState::Inactive {
            return Err(self.wrong_state("activate"));
        }
        self.state = LifecycleState::Active;
        Ok(())
    }

    fn on_deactivate(&mut self) -> DeviceResult<()> {
        if self.state != LifecycleState::Active {
            return Err(self.wrong_state("deactivate"));
        }
        // An inactive projector emits no light: really present black before saying so.
        self.present("deactivate", None)?;
        self.state = LifecycleState::Inactive;
        Ok(())
    }

    fn on_finalize(&mut self) -> DeviceResult<()> {
        let blanked = self.close();
        self.state = LifecycleState::Finalized;
        blanked.map_err(|e| self.fail(e))
    }
}

impl ProjectorRead for WindowProjector {
    /// The monitor's size once configured; (0, 0) before.
    fn resolution(&self) -> (u32, u32) {
        self.lock().map_or((0, 0), |o| o.size())
    }
    fn refresh_hz(&self) -> f64 {
        if let Some(hz) = self.config.refresh_hz {
            return hz;
        }
        let reported = self.monitor().and_then(|m| m.refresh_millihertz).filter(|&mhz| mhz > 0);
        reported.map_or(60.0, |mhz| mhz as f64 / 1000.0)
    }
    fn last_presentation(&self) -> Option<Presentation> {
        self.last
    }
    fn is_blank(&self) -> bool {
        self.lock().is_none_or(|o| !o.is_lit())
    }
}

impl Projector for WindowProjector {
    fn show(&mut self, frame: &ProjectorFrame) -> DeviceResult<Presentation> {
        self.present("show", Some(frame))
    }
    fn blank(&mut self) -> DeviceResult<Presentation> {
        self.present("blank", None)
    }
}
