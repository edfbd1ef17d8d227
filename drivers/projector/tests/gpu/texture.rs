//! Showing a texture that is already on the GPU (the compositing pass's output).

use crate::support::*;
use vilcap_api::{DeviceError, Projector, ProjectorRead};
use vilcap_projector::HeadlessProjector;

fn float_texture(p: &HeadlessProjector, width: u32, height: u32, usage: wgpu::TextureUsages) -> wgpu::Texture {
    let device = p.device().expect("device after configure");
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test source"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage,
        view_formats: &[],
    })
}

#[test]
fn a_float_texture_on_the_device_reads_back_byte_for_byte() {
    let _serial = serial();
    let (mut p, _clock) = active();
    let want = pattern();
    let texels: Vec<f32> = want.chunks_exact(3).flat_map(|px| [px[0] as f32 / 255.0, px[1] as f32 / 255.0, px[2] as f32 / 255.0, 1.0]).collect();
    let texture = float_texture(&p, W, H, wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST);
    p.queue().expect("queue").write_texture(
        texture.as_image_copy(),
        bytemuck::cast_slice(&texels),
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(W * 16), rows_per_image: Some(H) },
        texture.size(),
    );
    let presentation = p.show_texture(&texture, 77).expect("show a GPU texture");
    assert_eq!(presentation.frame_code, Some(77));
    let r = p.last_readback_frame().expect("a read-back");
    assert_eq!(r.frame_code, Some(77));
    assert_same_image(&r.rgb, &want);
    assert!(!p.is_blank());
}

#[test]
fn unusable_textures_are_refused_with_typed_errors() {
    let _serial = serial();
    let (mut p, _clock) = active();
    let wrong_size = float_texture(&p, W + 1, H, wgpu::TextureUsages::TEXTURE_BINDING);
    let err = p.show_texture(&wrong_size, 1).expect_err("a texture one pixel too wide");
    assert!(matches!(&err, DeviceError::Unsupported { what, .. } if what.contains("260x67")), "{err:?}");
    let unbindable = float_texture(&p, W, H, wgpu::TextureUsages::COPY_DST);
    let err = p.show_texture(&unbindable, 2).expect_err("a texture without TEXTURE_BINDING");
    assert!(matches!(&err, DeviceError::Unsupported { what, .. } if what.contains("TEXTURE_BINDING")), "{err:?}");
    assert!(p.last_readback().is_none(), "nothing was rendered");
}

#[test]
fn a_texture_from_another_device_is_a_typed_gpu_error_not_a_panic() {
    let _serial = serial();
    let (mut p, _clock) = active();
    let (other, _other_clock) = active();
    let foreign = float_texture(&other, W, H, wgpu::TextureUsages::TEXTURE_BINDING);
    // Passes every CPU check; only wgpu's validation can see the device mismatch.
    let err = p.show_texture(&foreign, 5).expect_err("a texture of another device");
    assert!(matches!(err, DeviceError::DeviceReported { code: vilcap_projector::error::GPU_ERROR_CODE, .. }), "{err:?}");
    // The projector still works afterwards.
    p.show(&frame_of(&pattern(), 6)).expect("show after a refused texture");
    assert_same_image(&p.last_readback().expect("read-back").2, &pattern());
}
