//! How a window projector is set up: which X display and monitor it covers, which GPU
//! adapter presents it, and its safety bounds.

use crate::config::AdapterChoice;

/// Which monitor the window covers, as winit lists them (`available_monitors()`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MonitorChoice {
    /// The n-th monitor in winit's order (0 is the first; under Xvfb the only one).
    Index(usize),
    /// The monitor whose name is exactly this (RandR's output name, e.g. `HDMI-1`).
    Name(String),
}

impl std::fmt::Display for MonitorChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MonitorChoice::Index(i) => write!(f, "#{i}"),
            MonitorChoice::Name(n) => write!(f, "{n:?}"),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct WindowConfig {
    /// Device name in errors and `DeviceInfo`.
    pub name: String,
    /// The X display the window must be on, e.g. `":0"`. winit opens `$DISPLAY`, once
    /// per process (see [`crate::window`]), so this is checked, not applied: `Some(d)`
    /// must equal `$DISPLAY` as the process's display thread found it, or configure
    /// fails with a typed error naming both. `None` takes `$DISPLAY` as it is.
    pub display: Option<String>,
    pub monitor: MonitorChoice,
    /// The refresh the engine plans with. `None`: the monitor's reported rate, or
    /// 60 Hz when it reports none (Xvfb does not).
    pub refresh_hz: Option<f64>,
    pub adapter: AdapterChoice,
    /// Backends to look for adapters on; `all()` lets `WGPU_BACKEND` pick, as for
    /// [`crate::HeadlessConfig::backends`].
    pub backends: wgpu::Backends,
    /// Real-time safety bound on opening the window and on one present.
    pub gpu_timeout_secs: f64,
    /// Where every shown frame draws its frame code (the rig's `[sync]`); none: no code.
    pub frame_code: Option<vilcap_api::FrameCodeLayout>,
}

impl WindowConfig {
    pub fn new(name: &str, monitor: MonitorChoice) -> Self {
        WindowConfig {
            name: name.to_string(),
            display: None,
            monitor,
            refresh_hz: None,
            adapter: AdapterChoice::Default,
            backends: wgpu::Backends::all(),
            gpu_timeout_secs: 30.0,
            frame_code: None,
        }
    }

    /// The backends actually searched (see [`Self::backends`]).
    pub fn effective_backends(&self) -> wgpu::Backends {
        crate::config::effective_backends(self.backends)
    }

    pub fn with_display(mut self, display: &str) -> Self {
        self.display = Some(display.to_string());
        self
    }

    /// Draw every shown frame's code on these cells (the rig's `[sync]`).
    pub fn with_frame_code(mut self, layout: Option<vilcap_api::FrameCodeLayout>) -> Self {
        self.frame_code = layout;
        self
    }

    pub fn with_adapter(mut self, adapter: AdapterChoice) -> Self {
        self.adapter = adapter;
        self
    }

    pub fn with_backends(mut self, backends: wgpu::Backends) -> Self {
        self.backends = backends;
        self
    }

    pub fn with_refresh_hz(mut self, refresh_hz: f64) -> Self {
        self.refresh_hz = Some(refresh_hz);
        self
    }
}
