//! `frame_ms`: the default rig (1024 × 768 projector, the 9 024-triangle default
//! object) rendered by camera 0 at the given size, all frame-dependent screen terms
//! on, for `frames` drive frames of one pose. The pose's geometry (primary rays,
//! shading points) is shared by its frames; each frame pays for its screen radiance
//! (g, M, black, flare, spreading), its emitter tree and the near-field sums.

use std::time::Instant;

use super::pose;
use crate::rig::error::{invalid, RigError};
use crate::rig::prepared::PreparedRig;
use crate::rig::radiance::DriveFrame;
use crate::rig::render::RigRenderOptions;
use crate::rig::world::RigWorld;

#[derive(Debug, Clone, PartialEq)]
pub struct FrameTiming {
    /// (pose setup + all frames) / frames.
    pub frame_ms: f64,
    pub pose_setup_ms: f64,
    pub per_frame_render_ms: f64,
    pub shading_points: usize,
    /// Cached cut entries per shading point (0 without the transport cache).
    pub mean_nodes_per_point: f64,
    /// The pose cache's transport entries, bytes.
    pub transport_bytes: usize,
    pub triangles: usize,
    pub width_px: u32,
    pub height_px: u32,
}

pub fn frame_timing(width_px: u32, height_px: u32, frames: u32, options: &RigRenderOptions) -> Result<FrameTiming, RigError> {
    // The default camera's pixel size, so a smaller camera is a central crop.
    let fov = 2.0 * ((384.0f64 / 3000.0) * height_px as f64 / 768.0).atan();
    frame_timing_with_fov(width_px, height_px, fov, frames, options)
}

/// `frame_timing` with camera 0's vertical field of view given: the default camera's
/// whole view at a small size is `2 atan(384 / 3000)` (a dry run's coarse camera).
pub fn frame_timing_with_fov(width_px: u32, height_px: u32, fov: f64, frames: u32, options: &RigRenderOptions) -> Result<FrameTiming, RigError> {
    if frames == 0 {
        return Err(invalid("frames", frames, "time at least one frame"));
    }
    let mut world = RigWorld::default();
    let body = world.cameras[0].body.clone();
    world.cameras[0] = RigWorld::default_camera("cam0", width_px, height_px, fov, [0.35, 0.92, -0.25])?;
    world.cameras[0].body = body;
    let triangles = world.object.as_ref().map_or(0, |o| o.mesh.triangles.len());
    let rig = PreparedRig::new(world)?;
    let (pw, ph) = (rig.footprints().width_px, rig.footprints().height_px);
    let drive: Vec<DriveFrame> = (0..frames)
        .map(|k| DriveFrame::Image {
            width_px: pw,
            height_px: ph,
            drive_rgb: (0..pw * ph)
                .map(|i| {
                    let (x, y) = ((i % pw) as f64 / pw as f64, (i / pw) as f64 / ph as f64);
                    let v = 0.5 + 0.5 * (6.0 * x + 4.0 * y + k as f64).sin();
                    [v, 0.8 * v, (1.0 - v).clamp(0.0, 1.0)]
                })
                .collect(),
        })
        .collect();
    let t0 = Instant::now();
    let cache = rig.prepare_pose(0, &pose(0.1, 0.4, [0.0; 3]), options)?;
    let setup = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    for f in &drive {
        let screen = rig.screen_radiance(f)?;
        let _ = cache.render_frame(&screen)?;
    }
    let per_frame = t1.elapsed().as_secs_f64() * 1e3 / frames as f64;
    Ok(FrameTiming {
        frame_ms: setup / frames as f64 + per_frame,
        pose_setup_ms: setup,
        per_frame_render_ms: per_frame,
        shading_points: cache.shading_point_count(),
        mean_nodes_per_point: cache.stats().mean_nodes_per_point,
        transport_bytes: cache.stats().transport_bytes,
        triangles,
        width_px,
        height_px,
    })
}
