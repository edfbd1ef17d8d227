//! The compositing on the CPU, pixel by pixel in f32, as the shader does it.

use super::direction::latlong_uv_f32;
use super::frame::{ComposeError, ComposeSetup, FramePose};
use super::mips::ProbeMips;
use super::screen_pixels::ScreenPixels;
use crate::levels::{split_primary, PrimarySplit, SplitCounts};

#[derive(Debug, Clone, PartialEq)]
pub struct ComposedFrame {
    pub width: u32,
    pub height: u32,
    /// RGB8 drive values, row 0 at the top.
    pub rgb: Vec<u8>,
    pub counts: SplitCounts,
}

/// Which (region, level) pairs show anything at a pose: a pair that shows nothing is
/// not captured.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelOccupancy {
    /// Lit pixels per region and level index (`level − range.min`).
    pub lit_pixels: Vec<Vec<u64>>,
    pub counts: SplitCounts,
}

impl LevelOccupancy {
    pub fn is_empty(&self, region: usize, level_index: usize) -> bool {
        self.lit_pixels.get(region).and_then(|r| r.get(level_index)).is_none_or(|n| *n == 0)
    }
}

fn check(screen: &ScreenPixels, setup: &ComposeSetup, mips: &ProbeMips, mask: Option<&[u8]>) -> Result<(), ComposeError> {
    let n = (screen.width * screen.height) as usize;
    if setup.regions.len() != screen.regions.count() {
        return Err(ComposeError::RegionCount { found: setup.regions.len(), regions: screen.regions.count() });
    }
    if let Some(m) = mask {
        if m.len() != n {
            return Err(ComposeError::Length { what: "window mask", found: m.len(), expected: n });
        }
    }
    if mips.levels.is_empty() || mips.levels.iter().any(|l| l.rgba.len() != (l.width * l.height) as usize || l.width == 0 || l.height == 0) {
        return Err(ComposeError::Mips);
    }
    Ok(())
}

/// The prefiltered probe value pixel `i` shows (probe RGB, averaged over the pixel's
/// solid angle at the object), or `None` where it shows nothing (masked, off the
/// screen, no flat-field gain). The screen radiance it stands for, the rig-ideal
/// light of that pixel, is `S_l · C` times it.
pub fn pixel_probe_value(i: usize, screen: &ScreenPixels, pose: &FramePose, mips: &ProbeMips, mask: Option<&[u8]>) -> Option<[f32; 3]> {
    if mask.is_some_and(|m| m[i] == 0) {
        return None;
    }
    let s = screen.point_m[i];
    let gain = screen.gain[i];
    if !(gain > 0.0) || !s[0].is_finite() {
        return None;
    }
    let o = pose.object_point_world_m;
    let r = [s[0] - o[0], s[1] - o[1], s[2] - o[2]];
    let dist2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    let inv_dist = 1.0 / dist2.sqrt();
    let rn = [r[0] * inv_dist, r[1] * inv_dist, r[2] * inv_dist];
    let a = screen.area_m2[i];
    let pixel_sr = (a[0] * rn[0] + a[1] * rn[1] + a[2] * rn[2]).abs() / dist2;
    let m = &pose.probe_from_world;
    let d = [0, 1, 2].map(|k| m[k][0] * rn[0] + m[k][1] * rn[1] + m[k][2] * rn[2]);
    let (u, v) = latlong_uv_f32(d);
    Some(mips.sample(u, v, pixel_sr))
}

/// `q` in projector primaries for pixel `i`, or `None` where it shows nothing.
pub(super) fn pixel_value(i: usize, screen: &ScreenPixels, setup: &ComposeSetup, pose: &FramePose, mips: &ProbeMips, mask: Option<&[u8]>) -> Option<[f32; 3]> {
    let value = pixel_probe_value(i, screen, pose, mips, mask)?;
    let c = &setup.regions[screen.region[i] as usize].primaries_from_probe;
    let inv_gain = 1.0 / screen.gain[i];
    Some([0, 1, 2].map(|k| (c[k][0] * value[0] + c[k][1] * value[1] + c[k][2] * value[2]) * inv_gain))
}

pub(super) fn split_pixel(q: [f32; 3], setup: &ComposeSetup) -> [PrimarySplit; 3] {
    [0, 1, 2].map(|k| split_primary(q[k], k, &setup.range, &setup.showable))
}

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()).min(16)
}

/// One frame: region `l` shows level `frame_levels[l]` (or nothing).
pub fn compose_frame(
    screen: &ScreenPixels,
    setup: &ComposeSetup,
    pose: &FramePose,
    mips: &ProbeMips,
    mask: Option<&[u8]>,
    frame_levels: &[Option<i32>],
) -> Result<ComposedFrame, ComposeError> {
    check(screen, setup, mips, mask)?;
    if frame_levels.len() != setup.regions.len() {
        return Err(ComposeError::Length { what: "frame levels", found: frame_levels.len(), expected: setup.regions.len() });
    }
    let n = (screen.width * screen.height) as usize;
    let mut rgb = vec![0u8; 3 * n];
    let rows_per_chunk = (screen.height as usize).div_ceil(threads()).max(1);
    let chunk_px = rows_per_chunk * screen.width as usize;
    let counts = std::thread::scope(|scope| {
        let handles: Vec<_> = rgb
            .chunks_mut(3 * chunk_px)
            .enumerate()
            .map(|(c, out)| {
                scope.spawn(move || {
                    let mut counts = SplitCounts::default();
                    for (j, px) in out.chunks_mut(3).enumerate() {
                        let i = c * chunk_px + j;
                        let Some(q) = pixel_value(i, screen, setup, pose, mips, mask) else { continue };
                        let Some(level) = frame_levels[screen.region[i] as usize] else { continue };
                        let split = split_pixel(q, setup);
                        for k in 0..3 {
                            counts.add(k, &split[k]);
                            px[k] = split[k].drive_at(&setup.range, level);
                        }
                    }
                    counts
                })
            })
            .collect();
        let mut total = SplitCounts::default();
        for h in handles {
            // A worker's panic is a bug; carry it on rather than lose its pixels' counts.
            match h.join() {
                Ok(c) => total.merge(&c),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        total
    });
    Ok(ComposedFrame { width: screen.width, height: screen.height, rgb, counts })
}

/// Every (region, level) pair's lit-pixel count at a pose (one full split per pixel).
pub fn level_occupancy(screen: &ScreenPixels, setup: &ComposeSetup, pose: &FramePose, mips: &ProbeMips, mask: Option<&[u8]>) -> Result<LevelOccupancy, ComposeError> {
    check(screen, setup, mips, mask)?;
    let levels = setup.range.count();
    let mut lit_pixels = vec![vec![0u64; levels]; setup.regions.len()];
    let mut counts = SplitCounts::default();
    for i in 0..(screen.width * screen.height) as usize {
        let Some(q) = pixel_value(i, screen, setup, pose, mips, mask) else { continue };
        let split = split_pixel(q, setup);
        let region = screen.region[i] as usize;
        for li in 0..levels {
            if split.iter().any(|s| s.drive[li] > 0) {
                lit_pixels[region][li] += 1;
            }
        }
        for k in 0..3 {
            counts.add(k, &split[k]);
        }
    }
    Ok(LevelOccupancy { lit_pixels, counts })
}
