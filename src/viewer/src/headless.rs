//! The pipeline drawing offscreen: into an `Rgba8Unorm` texture read back to the CPU
//! (`vilcap view --screenshot`, the tests, the frame-rate figure). The window draws
//! with the same [`SlfPipeline`], into its surface.

use crate::error::ViewerError;
use crate::gpu::Gpu;
use crate::live::Loaded;
use crate::pipeline::{FrameInfo, SlfPipeline, ViewState};
use std::sync::mpsc;

pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const TIMEOUT_SECS: f64 = 120.0;

pub struct Offscreen {
    pub gpu: Gpu,
    pipeline: SlfPipeline,
    size: (u32, u32),
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row_bytes: u32,
}

impl Offscreen {
    pub fn new(width: u32, height: u32) -> Result<Offscreen, ViewerError> {
        let gpu = Gpu::offscreen()?;
        gpu.check_size((width, height))?;
        let padded_row_bytes = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let device = &gpu.device;
        let (pipeline, texture, readback) = gpu.checked(|| {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("slf view offscreen"),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: OFFSCREEN_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let readback = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("slf view read-back"),
                size: padded_row_bytes as u64 * height as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            (SlfPipeline::new(device, OFFSCREEN_FORMAT), texture, readback)
        })?;
        let pipeline = pipeline.map_err(ViewerError::Gpu)?;
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Ok(Offscreen { gpu, pipeline, size: (width, height), texture, view, readback, padded_row_bytes })
    }

    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// Draw one frame and wait for the GPU; nothing is read back.
    pub fn draw(&mut self, loaded: Option<&Loaded>, state: &ViewState) -> Result<FrameInfo, ViewerError> {
        self.draw_and(loaded, state, false)
    }

    fn draw_and(&mut self, loaded: Option<&Loaded>, state: &ViewState, copy: bool) -> Result<FrameInfo, ViewerError> {
        let Offscreen { gpu, pipeline, size, texture, view, readback, padded_row_bytes } = self;
        let (device, queue) = (&gpu.device, &gpu.queue);
        let info = gpu.checked(|| {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("slf view offscreen") });
            let info = pipeline.encode(device, queue, &mut encoder, view, *size, loaded, state)?;
            if copy {
                encoder.copy_texture_to_buffer(
                    wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
                    wgpu::TexelCopyBufferInfo {
                        buffer: readback,
                        layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(*padded_row_bytes), rows_per_image: Some(size.1) },
                    },
                    wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
                );
            }
            queue.submit([encoder.finish()]);
            Ok::<_, String>(info)
        })?;
        let info = info.map_err(ViewerError::View)?;
        gpu.wait_idle(TIMEOUT_SECS)?;
        Ok(info)
    }

    /// Draw one frame and read it back as tightly packed RGB8, top row first.
    pub fn render(&mut self, loaded: Option<&Loaded>, state: &ViewState) -> Result<(Vec<u8>, FrameInfo), ViewerError> {
        let info = self.draw_and(loaded, state, true)?;
        let slice = self.readback.slice(..);
        let (tx, rx) = mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.gpu.wait_idle(TIMEOUT_SECS)?;
        match rx.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(ViewerError::Gpu(format!("mapping the read-back buffer: {e}"))),
            Err(_) => return Err(ViewerError::Gpu("the read-back buffer was not mapped after the GPU went idle".into())),
        }
        let (w, h) = self.size;
        let rgb = {
            let mapped = slice.get_mapped_range().map_err(|e| ViewerError::Gpu(format!("read-back range: {e}")))?;
            let mut rgb = Vec::with_capacity((w * h * 3) as usize);
            for row in mapped.chunks_exact(self.padded_row_bytes as usize).take(h as usize) {
                for px in row[..(w * 4) as usize].chunks_exact(4) {
                    rgb.extend_from_slice(&px[..3]);
                }
            }
            rgb
        };
        self.readback.unmap();
        Ok((rgb, info))
    }

    /// Frames a second drawing `loaded` at this size from views turning 1° a frame
    /// (so the vertex colours are evaluated again every frame, as while orbiting),
    /// over at least `frames` frames and `min_secs`; each frame waits for the GPU.
    /// Also returns the rate with the view held still (GPU work only).
    pub fn frame_rate(&mut self, loaded: &Loaded, state: &ViewState, frames: u32, min_secs: f64) -> Result<(f64, f64), ViewerError> {
        let measure = |this: &mut Offscreen, turning: bool| -> Result<f64, ViewerError> {
            let mut s = *state;
            this.draw(Some(loaded), &s)?;
            let start = std::time::Instant::now();
            let mut n = 0u32;
            while n < frames || start.elapsed().as_secs_f64() < min_secs {
                if turning {
                    s.view.azimuth_rad += 1f64.to_radians();
                }
                this.draw(Some(loaded), &s)?;
                n += 1;
            }
            Ok(n as f64 / start.elapsed().as_secs_f64())
        };
        let orbiting = measure(self, true)?;
        let still = measure(self, false)?;
        Ok((orbiting, still))
    }
}
