//! The offscreen output and its read-back: the texture the present pass renders into,
//! and a mappable buffer it is copied to so the bytes can be checked on the CPU.

use crate::error::ProjectorError;
use crate::gpu::GpuContext;
use crate::pipeline::OUTPUT_FORMAT;

const BYTES_PER_TEXEL: u32 = 4;

pub struct RenderTarget {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: TextureReadback,
}

impl RenderTarget {
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> RenderTarget {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("projector output"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OUTPUT_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        RenderTarget { texture, view, readback: TextureReadback::new(device, width, height) }
    }

    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Record the copy of the output into the read-back buffer.
    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder) {
        self.readback.encode_copy(encoder, &self.texture);
    }

    /// Map the read-back buffer (after the copy was submitted) and return the image as
    /// tightly packed RGB8, row 0 at the top, padding and alpha dropped.
    pub fn read_rgb(&self, gpu: &GpuContext, timeout_secs: f64) -> Result<Vec<u8>, ProjectorError> {
        self.readback.read_rgb(gpu, timeout_secs)
    }
}

/// A mappable buffer that an RGBA8 texture of one size is copied into.
pub struct TextureReadback {
    width: u32,
    height: u32,
    buffer: wgpu::Buffer,
    /// Rows in a texture→buffer copy start at multiples of COPY_BYTES_PER_ROW_ALIGNMENT.
    padded_row_bytes: u32,
}

impl TextureReadback {
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> TextureReadback {
        let padded_row_bytes = padded_row_bytes(width);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("projector read-back"),
            size: padded_row_bytes as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        TextureReadback { width, height, buffer, padded_row_bytes }
    }

    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(self.padded_row_bytes), rows_per_image: Some(self.height) },
            },
            wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
        );
    }

    pub fn read_rgb(&self, gpu: &GpuContext, timeout_secs: f64) -> Result<Vec<u8>, ProjectorError> {
        gpu.map_for_read(&self.buffer, timeout_secs, "the read-back buffer")?;
        let slice = self.buffer.slice(..);
        let rgb = {
            let mapped = slice.get_mapped_range().map_err(|e| ProjectorError::Link(format!("read-back range: {e}")))?;
            strip_padding(&mapped, self.width, self.height, self.padded_row_bytes)
        };
        self.buffer.unmap();
        Ok(rgb)
    }
}

/// Bytes per row of a copy, rounded up to wgpu's alignment.
pub fn padded_row_bytes(width: u32) -> u32 {
    let unpadded = width * BYTES_PER_TEXEL;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// Padded RGBA8 rows to tight RGB8.
pub fn strip_padding(padded: &[u8], width: u32, height: u32, padded_row_bytes: u32) -> Vec<u8> {
    let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
    for row in padded.chunks_exact(padded_row_bytes as usize).take(height as usize) {
        for px in row[..(width * BYTES_PER_TEXEL) as usize].chunks_exact(4) {
            rgb.extend_from_slice(&px[..3]);
        }
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_padded_to_the_copy_alignment() {
        assert_eq!(padded_row_bytes(64), 256);
        assert_eq!(padded_row_bytes(65), 512);
        assert_eq!(padded_row_bytes(1), 256);
    }

    #[test]
    fn padding_and_alpha_are_dropped_in_row_order() {
        // 2×2 image, rows padded to 12 bytes (8 used).
        let padded = [1, 2, 3, 255, 4, 5, 6, 255, 9, 9, 9, 9, 7, 8, 9, 255, 10, 11, 12, 255, 9, 9, 9, 9];
        assert_eq!(strip_padding(&padded, 2, 2, 12), vec![1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]);
    }
}
