//! A projector whose output is an offscreen texture: every frame is really rendered by
//! the present shader and read back, so the digital twin and the tests see the exact
//! bytes a fullscreen output would scan out.

use crate::config::HeadlessConfig;
use crate::error::ProjectorError;
use crate::gpu::GpuContext;
use crate::pipeline::PresentPipeline;
use crate::quantize;
use crate::target::RenderTarget;
use std::sync::Arc;
use vilcap_api::{
    Clock, ClockTime, DeviceInfo, DeviceResult, FrameContent, Lifecycle, LifecycleState, Presentation, PresentationSource,
    Projector, ProjectorFrame, ProjectorRead,
};

/// Format of the CPU frames' upload textures: already-quantised levels.
const UPLOAD_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// What the output held after the last render, as read back from the GPU.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Readback {
    /// The frame's code; `None` for black (blank, or deactivation).
    pub frame_code: Option<u64>,
    pub width: u32,
    pub height: u32,
    /// Tightly packed RGB8, row 0 at the top: round(v·255) per primary.
    pub rgb: Vec<u8>,
    pub presented_at: ClockTime,
}

/// Everything that exists only between configure and finalize.
struct Output {
    gpu: GpuContext,
    pipeline: PresentPipeline,
    target: RenderTarget,
    /// Reused upload textures: full size for `Pixels`, 1×1 for `Uniform`.
    pixels: wgpu::Texture,
    uniform: wgpu::Texture,
}

/// What one render draws.
enum Source<'a> {
    Black,
    Frame(&'a ProjectorFrame),
    Texture(&'a wgpu::Texture),
}

pub struct HeadlessProjector {
    config: HeadlessConfig,
    clock: Arc<dyn Clock>,
    state: LifecycleState,
    output: Option<Output>,
    last: Option<Presentation>,
    readback: Option<Readback>,
}

impl HeadlessProjector {
    pub fn new(config: HeadlessConfig, clock: Arc<dyn Clock>) -> Self {
        HeadlessProjector { config, clock, state: LifecycleState::Unconfigured, output: None, last: None, readback: None }
    }

    pub fn state(&self) -> LifecycleState {
        self.state
    }

    /// The adapter rendering the output (after configure).
    pub fn adapter_info(&self) -> Option<&wgpu::AdapterInfo> {
        self.output.as_ref().map(|o| &o.gpu.adapter_info)
    }

    /// The device the output lives on, for callers that render their own textures
    /// (e.g. the compositing pass) and hand them to [`Self::show_texture`].
    pub fn device(&self) -> Option<&wgpu::Device> {
        self.output.as_ref().map(|o| &o.gpu.device)
    }

    pub fn queue(&self) -> Option<&wgpu::Queue> {
        self.output.as_ref().map(|o| &o.gpu.queue)
    }

    /// Show a texture already on the GPU, with no CPU round trip: it is bound and
    /// rendered by the same present pass as CPU frames.
    ///
    /// It must be made on [`Self::device`], 2-D, the output's size (or 1×1 for a
    /// uniform field), single-sampled, float-sampled, with `TEXTURE_BINDING` usage.
    /// Texels are drive values; use a linear format (`Rgba8Unorm`, `Rgba16Float`,
    /// `Rgba32Float`): an `*Srgb` format would be decoded on load. Values are stored
    /// by the GPU's float→unorm conversion (round to nearest on lavapipe), so exact
    /// halves may round differently from [`crate::quantize::level`].
    pub fn show_texture(&mut self, texture: &wgpu::Texture, frame_code: u64) -> DeviceResult<Presentation> {
        self.present("show_texture", Some(frame_code), Source::Texture(texture))
    }

    /// The last read-back image: `(width, height, rgb)`, RGB8 tightly packed.
    pub fn last_readback(&self) -> Option<(u32, u32, Vec<u8>)> {
        self.readback.as_ref().map(|r| (r.width, r.height, r.rgb.clone()))
    }

    /// The last read-back with its frame code and presentation time.
    pub fn last_readback_frame(&self) -> Option<&Readback> {
        self.readback.as_ref()
    }

    fn fail(&self, e: ProjectorError) -> vilcap_api::DeviceError {
        e.into_device_error(&self.config.name)
    }

    fn present(&mut self, operation: &str, frame_code: Option<u64>, source: Source<'_>) -> DeviceResult<Presentation> {
        if self.state != LifecycleState::Active {
            return Err(self.fail(ProjectorError::WrongState { operation: operation.into(), state: self.state.to_string() }));
        }
        self.render(frame_code, source)
    }

    /// Render, read back and timestamp; the lifecycle check is the caller's.
    fn render(&mut self, frame_code: Option<u64>, source: Source<'_>) -> DeviceResult<Presentation> {
        let size = (self.config.width_px, self.config.height_px);
        let timeout_secs = self.config.gpu_timeout_secs;
        let Some(out) = self.output.as_ref() else {
            return Err(self.fail(ProjectorError::WrongState { operation: "render".into(), state: self.state.to_string() }));
        };
        let result = (|| {
            // Every check that can be made on the CPU comes first, as a typed error.
            let (texture, upload) = match source {
                Source::Black => (None, None),
                Source::Frame(frame) => {
                    let texture = upload_target(&out.pixels, &out.uniform, frame, size)?;
                    (Some(texture), Some((texture, quantize::rgba8(&frame.content))))
                }
                Source::Texture(texture) => {
                    PresentPipeline::check_source(texture, size)?;
                    (Some(texture), None)
                }
            };
            // The upload is inside the error scope too, so its errors belong to this call.
            out.gpu.checked(|| {
                if let Some((texture, texels)) = &upload {
                    write_texels(&out.gpu.queue, texture, texels);
                }
                let mut encoder = out.gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("present") });
                let code = crate::code_cells::uniform_bytes(self.config.frame_code.as_ref(), frame_code);
                out.pipeline.encode(&out.gpu.device, &mut encoder, out.target.view(), texture, &code);
                out.target.encode_copy(&mut encoder);
                out.gpu.queue.submit([encoder.finish()]);
            })?;
            out.target.read_rgb(&out.gpu, timeout_secs)
        })();
        let rgb = result.map_err(|e| self.fail(e))?;
        // Stamped after the GPU finished and the bytes are back: the earliest time
        // the frame is known to be on the output. Estimated, as nothing flips here.
        let presented_at = self.clock.now();
        let presentation = Presentation { frame_code, presented_at, source: PresentationSource::Estimated };
        self.readback = Some(Readback { frame_code, width: size.0, height: size.1, rgb, presented_at });
        self.last = Some(presentation);
        Ok(presentation)
    }
}

/// Check a frame against the output and pick the upload texture that fits its content.
pub(crate) fn upload_target<'a>(
    pixels: &'a wgpu::Texture,
    uniform: &'a wgpu::Texture,
    frame: &ProjectorFrame,
    size: (u32, u32),
) -> Result<&'a wgpu::Texture, ProjectorError> {
    if (frame.width, frame.height) != size {
        return Err(ProjectorError::BadSource(format!(
            "frame of {}x{} on a {}x{} projector",
            frame.width, frame.height, size.0, size.1
        )));
    }
    match &frame.content {
        FrameContent::Uniform(_) => Ok(uniform),
        FrameContent::Pixels(p) => {
            let expected = size.0 as usize * size.1 as usize * 3;
            if p.len() != expected {
                return Err(ProjectorError::BadSource(format!(
                    "frame {} holds {} drive values, a {}x{} RGB frame needs {expected}",
                    frame.frame_code,
                    p.len(),
                    size.0,
                    size.1
                )));
            }
            Ok(pixels)
        }
    }
}

/// Write tightly packed RGBA8 texels covering the whole texture.
pub(crate) fn write_texels(queue: &wgpu::Queue, texture: &wgpu::Texture, texels: &[u8]) {
    let extent = texture.size();
    queue.write_texture(
        texture.as_image_copy(),
        texels,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(extent.width * 4), rows_per_image: Some(extent.height) },
        extent,
    );
}

pub(crate) fn upload_texture(device: &wgpu::Device, label: &str, width: u32, height: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        // Non-sRGB, so a texel k loads as k/255 (no decode). Its own constant, not the
        // output's: were both sRGB, decode and encode would cancel and hide the error.
        format: UPLOAD_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

impl Lifecycle for HeadlessProjector {
    fn info(&self) -> DeviceInfo {
        let (w, h) = (self.config.width_px, self.config.height_px);
        let (model, serial, firmware) = match self.adapter_info() {
            Some(a) => (
                format!("headless wgpu output {w}x{h} Rgba8Unorm on {} ({:?}, {:?})", a.name, a.backend, a.device_type),
                format!("{:04x}:{:04x}", a.vendor, a.device),
                format!("{} {}", a.driver, a.driver_info),
            ),
            None => (format!("headless wgpu output {w}x{h} Rgba8Unorm (adapter not opened)"), String::new(), String::new()),
        };
        DeviceInfo { name: self.config.name.clone(), driver: "wgpu-headless".into(), model, serial, firmware }
    }

    fn on_configure(&mut self) -> DeviceResult<()> {
        if self.state != LifecycleState::Unconfigured {
            return Err(self.fail(ProjectorError::WrongState { operation: "configure".into(), state: self.state.to_string() }));
        }
        // The cheap check first, so an impossible size needs no GPU to be refused.
        let sides = [("width_px", self.config.width_px), ("height_px", self.config.height_px)];
        if let Some((quantity, _)) = sides.iter().find(|(_, v)| *v == 0) {
            return Err(self.fail(ProjectorError::Size { quantity: quantity.to_string(), requested: 0.0, min: 1.0, max: f64::INFINITY }));
        }
        let gpu = GpuContext::open(&self.config).map_err(|e| self.fail(e))?;
        let max = gpu.max_texture_side();
        for (quantity, value) in sides {
            if value > max {
                return Err(self.fail(ProjectorError::Size { quantity: quantity.into(), requested: value as f64, min: 1.0, max: max as f64 }));
            }
        }
        let (w, h) = (self.config.width_px, self.config.height_px);
        let device = &gpu.device;
        let (pipeline, target, pixels, uniform) = gpu
            .checked(|| {
                (
                    PresentPipeline::new(device),
                    RenderTarget::new(device, w, h),
                    upload_texture(device, "projector pixels", w, h),
                    upload_texture(device, "projector uniform", 1, 1),
                )
            })
            .map_err(|e| self.fail(e))?;
        self.output = Some(Output { gpu, pipeline, target, pixels, uniform });
        self.state = LifecycleState::Inactive;
        Ok(())
    }

    fn on_activate(&mut self) -> DeviceResult<()> {
        if self.state != LifecycleState::Inactive {
            return Err(self.fail(ProjectorError::WrongState { operation: "activate".into(), state: self.state.to_string() }));
        }
        self.state = LifecycleState::Active;
        Ok(())
    }

    fn on_deactivate(&mut self) -> DeviceResult<()> {
        // An inactive projector emits no light: really render black before saying so.
        self.render(None, Source::Black)?;
        self.state = LifecycleState::Inactive;
        Ok(())
    }

    fn on_finalize(&mut self) -> DeviceResult<()> {
        self.output = None;
        self.state = LifecycleState::Finalized;
        Ok(())
    }
}

impl ProjectorRead for HeadlessProjector {
    fn resolution(&self) -> (u32, u32) {
        (self.config.width_px, self.config.height_px)
    }
    fn refresh_hz(&self) -> f64 {
        self.config.refresh_hz
    }
    fn last_presentation(&self) -> Option<Presentation> {
        self.last
    }
    fn is_blank(&self) -> bool {
        // From the bytes themselves: a shown frame of zeros is as dark as a blank.
        // Nothing rendered yet is black too (wgpu zero-initialises the output).
        self.readback.as_ref().is_none_or(|r| r.rgb.iter().all(|&b| b == 0))
    }
}

impl Projector for HeadlessProjector {
    fn show(&mut self, frame: &ProjectorFrame) -> DeviceResult<Presentation> {
        self.present("show", Some(frame.frame_code), Source::Frame(frame))
    }
    fn blank(&mut self) -> DeviceResult<Presentation> {
        self.present("blank", None, Source::Black)
    }
}
