//! How a headless projector is set up: its size, its nominal refresh, and which GPU
//! adapter renders it.

/// Which adapter to render with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdapterChoice {
    /// Whatever wgpu picks by default (a real GPU where there is one).
    Default,
    /// A CPU adapter (Mesa's lavapipe, "llvmpipe"): the same bytes on every CI machine.
    /// Refused with a typed error when none is installed, never silently swapped.
    Software,
}

/// The backends an output searches for `backends`: left at `all()`, `WGPU_BACKEND` picks
/// them (as wgpu documents); a set chosen in code is kept, so code that names a backend
/// gets it.
pub fn effective_backends(backends: wgpu::Backends) -> wgpu::Backends {
    if backends == wgpu::Backends::all() {
        backends.with_env()
    } else {
        backends
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct HeadlessConfig {
    /// Device name in errors and `DeviceInfo`.
    pub name: String,
    pub width_px: u32,
    pub height_px: u32,
    /// Nominal refresh the engine plans with; a headless output has no scan-out.
    pub refresh_hz: f64,
    pub adapter: AdapterChoice,
    /// Backends to look for adapters on. Left at `all()`, `WGPU_BACKEND` picks them (as
    /// wgpu documents); a set chosen here is kept, so code that names a backend gets it.
    pub backends: wgpu::Backends,
    /// Real-time safety bound on one render plus read-back (not part of the schedule).
    pub gpu_timeout_secs: f64,
    /// Where every shown frame draws its frame code (the rig's `[sync]`); none: no code.
    pub frame_code: Option<vilcap_api::FrameCodeLayout>,
}

impl HeadlessConfig {
    pub fn new(name: &str, width_px: u32, height_px: u32) -> Self {
        HeadlessConfig {
            name: name.to_string(),
            width_px,
            height_px,
            refresh_hz: 60.0,
            adapter: AdapterChoice::Default,
            backends: wgpu::Backends::all(),
            // Generous: lavapipe on two loaded cores renders a 4K frame in well under this.
            gpu_timeout_secs: 30.0,
            frame_code: None,
        }
    }

    /// The backends actually searched (see [`Self::backends`]).
    pub fn effective_backends(&self) -> wgpu::Backends {
        effective_backends(self.backends)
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
        self.refresh_hz = refresh_hz;
        self
    }
}
