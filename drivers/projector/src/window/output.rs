//! The window's surface and everything that draws on it: the shared present pipeline
//! into a linear (non-sRGB) surface format, with Fifo presentation (vsync).

use super::config::WindowConfig;
use super::event_loop::{MonitorInfo, Opened};
use crate::error::ProjectorError;
use crate::gpu::GpuContext;
use crate::headless::{upload_target, upload_texture, write_texels};
use crate::pipeline::PresentPipeline;
use crate::quantize;
use std::sync::Arc;
use vilcap_api::ProjectorFrame;
use winit::window::Window;

/// Linear 8-bit formats the present pass may store into, in order of preference.
/// An `*Srgb` surface would encode every drive value on store, so none is accepted.
const LINEAR_FORMATS: [wgpu::TextureFormat; 2] = [wgpu::TextureFormat::Bgra8Unorm, wgpu::TextureFormat::Rgba8Unorm];

/// Which upload texture the window shows now (kept for re-presenting after an expose).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shown {
    Black,
    Pixels,
    Uniform,
}

pub(crate) struct WindowOutput {
    // Field order is drop order: the surface goes before the window it draws on.
    surface: wgpu::Surface<'static>,
    surface_config: wgpu::SurfaceConfiguration,
    pipeline: PresentPipeline,
    pixels: wgpu::Texture,
    uniform: wgpu::Texture,
    pub gpu: GpuContext,
    pub window: Arc<Window>,
    pub monitor: MonitorInfo,
    shown: Shown,
    /// Whether the last picture presented had any lit pixel.
    lit: bool,
    timeout_secs: f64,
    /// Where frames draw their code, and the shown frame's cells (code_cells.rs).
    frame_code: Option<vilcap_api::FrameCodeLayout>,
    code: Vec<u8>,
}

impl WindowOutput {
    /// Put a device and a configured surface on the opened window; shows black.
    pub fn new(config: &WindowConfig, opened: Opened) -> Result<WindowOutput, ProjectorError> {
        let Opened { window, monitor, display } = opened;
        let backends = config.effective_backends();
        // GL (EGL) needs the display the window lives on when the instance is made.
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(Box::new(display));
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| ProjectorError::Window { operation: "create surface".into(), message: e.to_string() })?;
        let gpu = GpuContext::open_for_surface(instance, config.adapter, backends, &surface)?;
        let caps = surface.get_capabilities(&gpu.adapter);
        let Some(format) = LINEAR_FORMATS.into_iter().find(|f| caps.formats.contains(f)) else {
            return Err(ProjectorError::SurfaceFormat { offered: format!("{:?}", caps.formats) });
        };
        let (width, height) = monitor.size;
        let max = gpu.max_texture_side();
        for (quantity, value) in [("monitor width", width), ("monitor height", height)] {
            if value == 0 || value > max {
                return Err(ProjectorError::Size { quantity: quantity.into(), requested: value as f64, min: 1.0, max: max as f64 });
            }
        }
        let surface_config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width,
            height,
            // Fifo: one picture per vertical blank, never torn; always supported.
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            // sRGB is how the display interprets the bytes; the bytes themselves are
            // stored linearly (the format is not `*Srgb`), so nothing is re-encoded.
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        let device = &gpu.device;
        let (pipeline, pixels, uniform) = gpu.checked(|| {
            surface.configure(device, &surface_config);
            (
                PresentPipeline::for_surface(device, format),
                upload_texture(device, "window pixels", width, height),
                upload_texture(device, "window uniform", 1, 1),
            )
        })?;
        let pipeline = pipeline?;
        let mut output = WindowOutput {
            surface,
            surface_config,
            pipeline,
            pixels,
            uniform,
            gpu,
            window,
            monitor,
            shown: Shown::Black,
            lit: false,
            timeout_secs: config.gpu_timeout_secs,
            frame_code: config.frame_code.clone(),
            code: crate::code_cells::uniform_bytes(None, None),
        };
        output.present(Shown::Black)?;
        Ok(output)
    }

    pub fn size(&self) -> (u32, u32) {
        (self.surface_config.width, self.surface_config.height)
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.surface_config.format
    }

    pub fn is_lit(&self) -> bool {
        self.lit
    }

    /// Check the frame (a refusal changes nothing on the window), upload and present it.
    pub fn show(&mut self, frame: &ProjectorFrame) -> Result<(), ProjectorError> {
        let texture = upload_target(&self.pixels, &self.uniform, frame, self.size())?;
        let shown = if std::ptr::eq(texture, &self.pixels) { Shown::Pixels } else { Shown::Uniform };
        let texels = quantize::rgba8(&frame.content);
        let code_lit = self.frame_code.as_ref().is_some_and(|l| l.cell_drives(frame.frame_code).iter().any(|d| quantize::level(*d) > 0));
        let lit = code_lit || texels.chunks_exact(4).any(|t| t[..3].iter().any(|&b| b != 0));
        let (queue, texture) = (&self.gpu.queue, texture);
        self.gpu.checked(|| write_texels(queue, texture, &texels))?;
        let previous = std::mem::replace(&mut self.code, crate::code_cells::uniform_bytes(self.frame_code.as_ref(), Some(frame.frame_code)));
        if let Err(e) = self.present(shown) {
            self.code = previous;
            return Err(e);
        }
        self.lit = lit;
        Ok(())
    }

    pub fn blank(&mut self) -> Result<(), ProjectorError> {
        self.present(Shown::Black)
    }

    /// Present what is shown again (after the X server threw the picture away).
    pub fn redraw(&mut self) -> Result<(), ProjectorError> {
        self.present(self.shown)
    }

    /// Render `shown` into the next surface texture and queue it for presentation;
    /// returns once the GPU has finished the render.
    fn present(&mut self, shown: Shown) -> Result<(), ProjectorError> {
        let result = self.try_present(shown);
        if result.is_ok() {
            self.shown = shown;
            if shown == Shown::Black {
                self.lit = false;
            }
        }
        result
    }

    fn try_present(&self, shown: Shown) -> Result<(), ProjectorError> {
        let source = match shown {
            Shown::Black => None,
            Shown::Pixels => Some(&self.pixels),
            Shown::Uniform => Some(&self.uniform),
        };
        let frame = self.acquire()?;
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let (device, queue, pipeline) = (&self.gpu.device, &self.gpu.queue, &self.pipeline);
        self.gpu.checked(|| {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("window present") });
            pipeline.encode(device, &mut encoder, &view, source, &self.code);
            queue.submit([encoder.finish()]);
        })?;
        queue.present(frame);
        self.gpu.wait_idle(self.timeout_secs)
    }

    /// The next surface texture; an outdated or lost surface is configured again, once.
    fn acquire(&self) -> Result<wgpu::SurfaceTexture, ProjectorError> {
        for attempt in 0..2 {
            match self.surface.get_current_texture() {
                wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => return Ok(t),
                wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost if attempt == 0 => {
                    let (device, config) = (&self.gpu.device, &self.surface_config);
                    self.gpu.checked(|| self.surface.configure(device, config))?;
                }
                other => {
                    return Err(ProjectorError::Window { operation: "acquire surface texture".into(), message: format!("{other:?}") });
                }
            }
        }
        unreachable!("the loop returns on its second attempt")
    }
}
