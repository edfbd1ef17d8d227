//! The process's one winit event loop, on a thread of its own.
//!
//! winit allows one event loop per process, ever (a second `build` is refused), so
//! every window projector shares this one: it is started by the first configure and
//! lives as long as the process. Projectors talk to it through an [`EventLoopProxy`]
//! user event carrying a reply channel. It opens windows (which needs the loop) and
//! re-presents a window's picture when the X server exposes it; rendering itself is
//! done by the projector's own thread.

use super::config::MonitorChoice;
use super::output::WindowOutput;
use crate::error::ProjectorError;
use std::collections::HashMap;
use std::sync::{mpsc, Arc, Mutex, OnceLock, Weak};
use std::time::Duration;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop, EventLoopProxy, OwnedDisplayHandle};
use winit::monitor::MonitorHandle;
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::window::{Fullscreen, Window, WindowId};

/// A monitor as the window was placed on it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MonitorInfo {
    /// Its place in winit's list.
    pub index: usize,
    pub name: String,
    /// Top-left corner in the X screen, in pixels.
    pub position: (i32, i32),
    pub size: (u32, u32),
    pub refresh_millihertz: Option<u32>,
}

pub(crate) struct Opened {
    pub window: Arc<Window>,
    pub monitor: MonitorInfo,
    pub display: OwnedDisplayHandle,
}

pub(crate) enum Command {
    Open { monitor: MonitorChoice, title: String, reply: mpsc::Sender<Result<Opened, ProjectorError>> },
    /// Re-present this output whenever the X server exposes its window.
    Watch { window: WindowId, output: Weak<Mutex<WindowOutput>> },
    /// Destroy the window here: winit's X11 `Drop` queues the request without flushing
    /// it, and this loop's next poll of the connection flushes.
    Close { window: Arc<Window>, reply: mpsc::Sender<()> },
}

pub(crate) struct DisplayThread {
    proxy: Mutex<EventLoopProxy<Command>>,
    /// `$DISPLAY` when the loop was opened (what Xlib connected to).
    pub display: Option<String>,
}

static THREAD: OnceLock<Result<DisplayThread, ProjectorError>> = OnceLock::new();

/// The display thread, started on first use. A failure to open the display is kept:
/// winit would refuse a second event loop anyway.
pub(crate) fn display_thread() -> Result<&'static DisplayThread, ProjectorError> {
    THREAD.get_or_init(start).as_ref().map_err(Clone::clone)
}

fn start() -> Result<DisplayThread, ProjectorError> {
    let display = std::env::var("DISPLAY").ok();
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("vilcap-projector-x11".into())
        .spawn(move || {
            // X11 only: the projector window is tested under Xvfb, and X11 is what the
            // rig's projector output runs.
            let built = EventLoop::<Command>::with_user_event().with_x11().with_any_thread(true).build();
            let event_loop = match built {
                Ok(l) => l,
                Err(e) => {
                    let _ = tx.send(Err(ProjectorError::Display(format!("cannot open the X11 event loop ($DISPLAY = {:?}): {e}", std::env::var("DISPLAY").ok()))));
                    return;
                }
            };
            let _ = tx.send(Ok(event_loop.create_proxy()));
            let mut app = App { watched: HashMap::new() };
            if let Err(e) = event_loop.run_app(&mut app) {
                eprintln!("vilcap-projector: the X11 event loop stopped: {e}");
            }
        })
        .map_err(|e| ProjectorError::Display(format!("cannot start the display thread: {e}")))?;
    let proxy = rx.recv().map_err(|_| ProjectorError::Display("the display thread died while opening the X display".into()))??;
    Ok(DisplayThread { proxy: Mutex::new(proxy), display })
}

impl DisplayThread {
    fn send(&self, command: Command) -> Result<(), ProjectorError> {
        let proxy = self.proxy.lock().unwrap_or_else(|p| p.into_inner());
        proxy.send_event(command).map_err(|_| ProjectorError::Display("the X11 event loop has stopped".into()))
    }

    /// Open a borderless window covering `monitor`; waits at most `timeout`.
    pub fn open(&self, monitor: MonitorChoice, title: &str, timeout: Duration) -> Result<Opened, ProjectorError> {
        let (reply, rx) = mpsc::channel();
        self.send(Command::Open { monitor, title: title.to_string(), reply })?;
        match rx.recv_timeout(timeout) {
            Ok(result) => result,
            Err(mpsc::RecvTimeoutError::Timeout) => Err(ProjectorError::Timeout { after_secs: timeout.as_secs_f64() }),
            Err(mpsc::RecvTimeoutError::Disconnected) => Err(ProjectorError::Display("the X11 event loop stopped while opening the window".into())),
        }
    }

    pub fn watch(&self, window: WindowId, output: Weak<Mutex<WindowOutput>>) -> Result<(), ProjectorError> {
        self.send(Command::Watch { window, output })
    }

    /// Hand the window to the loop to destroy; waits at most `timeout` for it.
    pub fn close(&self, window: Arc<Window>, timeout: Duration) {
        let (reply, rx) = mpsc::channel();
        if self.send(Command::Close { window, reply }).is_ok() {
            let _ = rx.recv_timeout(timeout);
        }
    }
}

struct App {
    watched: HashMap<WindowId, Weak<Mutex<WindowOutput>>>,
}

impl ApplicationHandler<Command> for App {
    fn resumed(&mut self, _event_loop: &ActiveEventLoop) {}

    fn user_event(&mut self, event_loop: &ActiveEventLoop, command: Command) {
        match command {
            Command::Open { monitor, title, reply } => {
                let _ = reply.send(open(event_loop, &monitor, &title));
            }
            Command::Watch { window, output } => {
                self.watched.insert(window, output);
            }
            Command::Close { window, reply } => {
                self.watched.remove(&window.id());
                drop(window);
                let _ = reply.send(());
            }
        }
    }

    fn window_event(&mut self, _event_loop: &ActiveEventLoop, id: WindowId, event: WindowEvent) {
        if event != WindowEvent::RedrawRequested {
            return;
        }
        // The X server threw the window's picture away (it was mapped, or uncovered):
        // put the last one back. Skipped while the projector itself is presenting, as
        // that present paints the window anyway.
        if let Some(output) = self.watched.get(&id).and_then(Weak::upgrade) {
            if let Ok(mut output) = output.try_lock() {
                if let Err(e) = output.redraw() {
                    eprintln!("vilcap-projector: redraw after expose failed: {e}");
                }
            }
        }
    }
}

fn describe(index: usize, m: &MonitorHandle) -> MonitorInfo {
    let (p, s) = (m.position(), m.size());
    MonitorInfo {
        index,
        name: m.name().unwrap_or_default(),
        position: (p.x, p.y),
        size: (s.width, s.height),
        refresh_millihertz: m.refresh_rate_millihertz(),
    }
}

fn open(event_loop: &ActiveEventLoop, choice: &MonitorChoice, title: &str) -> Result<Opened, ProjectorError> {
    let monitors: Vec<MonitorHandle> = event_loop.available_monitors().collect();
    let found = monitors.iter().enumerate().find(|(i, m)| match choice {
        MonitorChoice::Index(n) => i == n,
        MonitorChoice::Name(name) => m.name().as_deref() == Some(name.as_str()),
    });
    let Some((index, handle)) = found else {
        let seen = monitors
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let d = describe(i, m);
                format!("#{i} {:?} {}x{} at ({}, {})", d.name, d.size.0, d.size.1, d.position.0, d.position.1)
            })
            .collect::<Vec<_>>()
            .join(", ");
        return Err(ProjectorError::NoMonitor { wanted: choice.to_string(), seen });
    };
    let monitor = describe(index, handle);
    // Bare X (Xvfb, a kiosk) has no window manager to honour a fullscreen request, so
    // the window places and sizes itself on the monitor; the request is made as well,
    // for a window manager that would otherwise add a panel or move it.
    let attributes = Window::default_attributes()
        .with_title(title)
        .with_decorations(false)
        .with_resizable(false)
        .with_position(PhysicalPosition::new(monitor.position.0, monitor.position.1))
        .with_inner_size(PhysicalSize::new(monitor.size.0, monitor.size.1))
        .with_fullscreen(Some(Fullscreen::Borderless(Some(handle.clone()))));
    let window = event_loop
        .create_window(attributes)
        .map_err(|e| ProjectorError::Window { operation: "create".into(), message: e.to_string() })?;
    Ok(Opened { window: Arc::new(window), monitor, display: event_loop.owned_display_handle() })
}
