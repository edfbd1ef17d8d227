//! The window: a winit 0.30 event loop on the main thread (X11), a wgpu surface in a
//! linear 8-bit format (the shader stores encoded levels, so an sRGB surface would
//! encode them twice) and the shared [`SlfPipeline`]. Mouse drag orbits, the wheel
//! zooms, `p` toggles the overlay (ψ from the file, or the sampling density where the
//! file holds no ψ; the title says which), `q` or Esc quits. The SLF is
//! watched ([`Watcher`]) and redrawn when a capture writes a new snapshot.

use crate::error::ViewerError;
use crate::gpu::Gpu;
use crate::live::{Loaded, Update, Watcher};
use crate::overlay::Overlay;
use crate::pipeline::{SlfPipeline, ViewState};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::window::{Window, WindowId};

const LINEAR_FORMATS: [wgpu::TextureFormat; 2] = [wgpu::TextureFormat::Bgra8Unorm, wgpu::TextureFormat::Rgba8Unorm];
const GPU_TIMEOUT_SECS: f64 = 60.0;

pub struct WindowOptions {
    /// The folder holding `slf.json` (watched).
    pub folder: PathBuf,
    /// The snapshot read at start, if it could be.
    pub initial: Option<Loaded>,
    /// Why it could not, shown until one is read.
    pub initial_problem: Option<String>,
    pub size: (u32, u32),
    pub state: ViewState,
    pub poll_interval: Duration,
}

struct Shown {
    // Field order is drop order: the surface goes before the window it draws on.
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    pipeline: SlfPipeline,
    gpu: Gpu,
    window: Arc<Window>,
}

struct App {
    options: WindowOptions,
    loaded: Option<Loaded>,
    problem: Option<String>,
    state: ViewState,
    shown: Option<Shown>,
    failure: Option<ViewerError>,
    cursor: Option<PhysicalPosition<f64>>,
    dragging: bool,
    exposure_shown: Option<f64>,
    watcher: Option<Watcher>,
    proxy: Option<winit::event_loop::EventLoopProxy<Update>>,
}

/// Open the window and run until it is closed. Returns the first failure.
pub fn run_window(options: WindowOptions) -> Result<(), ViewerError> {
    let event_loop = EventLoop::<Update>::with_user_event()
        .with_x11()
        .build()
        .map_err(|e| ViewerError::Display(format!("cannot open the X11 event loop ($DISPLAY = {:?}): {e}", std::env::var("DISPLAY").ok())))?;
    let watcher = Watcher::new(&options.folder, options.initial.as_ref());
    let mut app = App {
        loaded: options.initial.clone(),
        problem: options.initial_problem.clone(),
        state: options.state,
        options,
        shown: None,
        failure: None,
        cursor: None,
        dragging: false,
        exposure_shown: None,
        watcher: Some(watcher),
        proxy: Some(event_loop.create_proxy()),
    };
    event_loop.run_app(&mut app).map_err(|e| ViewerError::Display(format!("the event loop stopped: {e}")))?;
    match app.failure.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

impl App {
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<Shown, ViewerError> {
        let (w, h) = self.options.size;
        let attributes = Window::default_attributes()
            .with_title(self.title())
            .with_position(PhysicalPosition::new(0, 0))
            .with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attributes).map_err(|e| ViewerError::Window { operation: "create".into(), message: e.to_string() })?);
        // GL (EGL) needs the display the window lives on when the instance is made.
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(Box::new(event_loop.owned_display_handle()));
        desc.backends = crate::gpu::backends();
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(window.clone()).map_err(|e| ViewerError::Window { operation: "create surface".into(), message: e.to_string() })?;
        let gpu = Gpu::on(instance, Some(&surface))?;
        let caps = surface.get_capabilities(&gpu.adapter);
        let Some(format) = LINEAR_FORMATS.into_iter().find(|f| caps.formats.contains(f)) else {
            return Err(ViewerError::Window { operation: "choose a surface format".into(), message: format!("no linear 8-bit format among {:?}", caps.formats) });
        };
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        gpu.check_size((config.width, config.height))?;
        let device = &gpu.device;
        let pipeline = gpu.checked(|| {
            surface.configure(device, &config);
            SlfPipeline::new(device, format)
        })?;
        let pipeline = pipeline.map_err(ViewerError::Gpu)?;
        Ok(Shown { surface, config, pipeline, gpu, window })
    }

    fn title(&self) -> String {
        let mut t = format!("vilcap view — {}", self.options.folder.display());
        if let Some(l) = &self.loaded {
            t += &format!(" — sequence {}, {} images", l.snapshot.sequence, l.snapshot.images);
        }
        if let Some(e) = self.exposure_shown {
            t += &format!(" — exposure {e:.4}");
        }
        if self.state.overlay {
            match &self.loaded {
                Some(l) => t += &format!(" — overlay: {}", Overlay::choose(true, l).describe()),
                None => t += " — overlay on",
            }
        }
        if let Some(p) = &self.problem {
            t += &format!(" — {}: {p}", if self.loaded.is_some() { "showing the last good snapshot" } else { "waiting for the SLF" });
        }
        t
    }

    fn retitle(&self) {
        if let Some(s) = &self.shown {
            s.window.set_title(&self.title());
        }
    }

    fn draw(&mut self) -> Result<(), ViewerError> {
        let Some(shown) = self.shown.as_mut() else { return Ok(()) };
        let frame = match shown.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                let (device, config) = (&shown.gpu.device, &shown.config);
                shown.gpu.checked(|| shown.surface.configure(device, config))?;
                shown.window.request_redraw();
                return Ok(());
            }
            other => return Err(ViewerError::Window { operation: "acquire surface texture".into(), message: format!("{other:?}") }),
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let size = (shown.config.width, shown.config.height);
        let Shown { gpu, pipeline, .. } = shown;
        let (device, queue) = (&gpu.device, &gpu.queue);
        let loaded = self.loaded.as_ref();
        let state = &self.state;
        let info = gpu.checked(|| {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("slf view window") });
            let info = pipeline.encode(device, queue, &mut encoder, &view, size, loaded, state);
            queue.submit([encoder.finish()]);
            info
        })?;
        let info = info.map_err(ViewerError::View)?;
        queue.present(frame);
        gpu.wait_idle(GPU_TIMEOUT_SECS)?;
        let exposure = loaded.map(|_| info.exposure);
        if exposure != self.exposure_shown {
            self.exposure_shown = exposure;
            self.retitle();
        }
        Ok(())
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: ViewerError) {
        self.failure.get_or_insert(e);
        event_loop.exit();
    }

    fn redraw(&self) {
        if let Some(s) = &self.shown {
            s.window.request_redraw();
        }
    }
}

impl ApplicationHandler<Update> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.shown.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(shown) => {
                shown.window.request_redraw();
                self.shown = Some(shown);
            }
            Err(e) => return self.fail(event_loop, e),
        }
        if let (Some(watcher), Some(proxy)) = (self.watcher.take(), self.proxy.take()) {
            if let Err(e) = watcher.spawn(self.options.poll_interval, move |u| proxy.send_event(u).is_ok()) {
                eprintln!("vilcap view: cannot watch the SLF for updates: {e}");
            }
        }
    }

    fn user_event(&mut self, _event_loop: &ActiveEventLoop, update: Update) {
        match update {
            Update::Snapshot(loaded) => {
                self.loaded = Some(loaded);
                self.problem = None;
            }
            Update::Problem(p) => {
                eprintln!("vilcap view: {p}{}", if self.loaded.is_some() { " (showing the last good snapshot)" } else { "" });
                self.problem = Some(p);
            }
        }
        self.retitle();
        self.redraw();
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested | WindowEvent::Destroyed => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(s) = self.shown.as_mut() {
                    if size.width > 0 && size.height > 0 && (size.width, size.height) != (s.config.width, s.config.height) {
                        s.config.width = size.width;
                        s.config.height = size.height;
                        let (device, config) = (&s.gpu.device, &s.config);
                        if let Err(e) = s.gpu.checked(|| s.surface.configure(device, config)) {
                            return self.fail(event_loop, e);
                        }
                    }
                }
                self.redraw();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.draw() {
                    self.fail(event_loop, e);
                }
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => match event.logical_key.as_ref() {
                Key::Named(NamedKey::Escape) => event_loop.exit(),
                Key::Character(c) if c.eq_ignore_ascii_case("q") => event_loop.exit(),
                Key::Character(c) if c.eq_ignore_ascii_case("p") => {
                    self.state.overlay = !self.state.overlay;
                    self.retitle();
                    self.redraw();
                }
                _ => {}
            },
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => self.dragging = state == ElementState::Pressed,
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some(last)) = (self.dragging, self.cursor) {
                    self.state.view = self.state.view.dragged(position.x - last.x, position.y - last.y);
                    self.redraw();
                }
                self.cursor = Some(position);
            }
            WindowEvent::CursorLeft { .. } => self.cursor = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                self.state.view = self.state.view.zoomed(lines);
                self.redraw();
            }
            _ => {}
        }
    }
}
