//! The frame code's cells, drawn by the present shader over any content: read back
//! exactly where the layout puts them, the rest of the frame untouched, none when blank.

use crate::support::*;
use std::sync::Arc;
use vilcap_api::{Clock, FrameCodeLayout, FrameContent, Lifecycle, PixelRect, Projector, ProjectorFrame, VirtualClock};
use vilcap_projector::HeadlessProjector;

fn layout() -> FrameCodeLayout {
    // 4 bits on 8 cells of 5 × 4 px along the top, one pixel in from the corner.
    FrameCodeLayout::new(4, PixelRect::row(8, [1, 1], [5, 4], [6, 0]), 1.0, (W, H)).unwrap()
}

fn coded() -> HeadlessProjector {
    let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
    let mut config = config();
    config.frame_code = Some(layout());
    let mut p = HeadlessProjector::new(config, clock);
    p.on_configure().expect("a GPU adapter (CI installs lavapipe)");
    p.on_activate().unwrap();
    p
}

/// `base` with the cells of `frame_code` painted in: lit 255, dark 0.
fn expected(base: &[u8], frame_code: u64) -> Vec<u8> {
    let mut want = base.to_vec();
    let l = layout();
    for (cell, drive) in l.cells.iter().zip(l.cell_drives(frame_code)) {
        let level = if drive > 0.0 { 255 } else { 0 };
        for y in cell.y..cell.y + cell.height {
            for x in cell.x..cell.x + cell.width {
                let i = ((y * W + x) * 3) as usize;
                want[i..i + 3].copy_from_slice(&[level; 3]);
            }
        }
    }
    want
}

#[test]
fn each_frame_shows_its_code_over_pixels_and_uniform_content() {
    let _serial = serial();
    let mut p = coded();
    let base = pattern();
    for code in [0u64, 5, 6, 21] {
        p.show(&frame_of(&base, code)).unwrap();
        let (_, _, got) = p.last_readback().unwrap();
        assert_same_image(&got, &expected(&base, code));
    }
    let grey = [100u8; 3].repeat((W * H) as usize);
    p.show(&ProjectorFrame { frame_code: 9, width: W, height: H, content: FrameContent::Uniform([100.0 / 255.0; 3]) }).unwrap();
    let (_, _, got) = p.last_readback().unwrap();
    assert_same_image(&got, &expected(&grey, 9));
    // Consecutive codes differ: the cells of 9 and 10 are not the same picture.
    assert_ne!(expected(&grey, 9), expected(&grey, 10));
}

#[test]
fn a_gpu_texture_carries_the_code_too_and_blank_shows_none() {
    let _serial = serial();
    let mut p = coded();
    let device = p.device().unwrap().clone();
    let queue = p.queue().unwrap().clone();
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("a white field"),
        size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        texture.as_image_copy(),
        &[255, 255, 255, 255],
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4), rows_per_image: Some(1) },
        wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
    );
    p.show_texture(&texture, 3).unwrap();
    let (_, _, got) = p.last_readback().unwrap();
    assert_same_image(&got, &expected(&[255u8; 3].repeat((W * H) as usize), 3));
    p.blank().unwrap();
    let (_, _, got) = p.last_readback().unwrap();
    assert!(got.iter().all(|b| *b == 0), "blank shows no code");
}
