//! What each (region, level) pair of a pose lights, predicted before anything is shown:
//! the irradiance its drives put on a reference point at the object (for the
//! multiplexing chooser's rates, image-formation.md, Multiplexing).
//!
//! Pixel `p` at level `L` shows the showable values `Λ_L(p)` (`ĝ` of its drives, full
//! drive = 1), which the screen emits as camera RGB `G(p) · M D Λ_L(p)` above the
//! black `G(p) · M g(0)` (`M` the mixing, `D` the response's span per primary; camera
//! counts/s as the calibration measures screen radiance). A point with normal `n` at
//! the object's reference point receives
//!
//! ```text
//! E_{l,L}(n) = Σ_{p ∈ l} G(p) M D Λ_L(p) (n·ω_p)⁺ dω_p
//! ```
//!
//! and a Lambertian point of albedo ρ there is seen at `ρ/π · E` (counts/s at the
//! camera, in the same units). The black light comes from every pixel on the screen,
//! masked or not.

use super::cpu::{pixel_value, split_pixel};
use super::frame::{ComposeError, ComposeSetup, FramePose};
use super::mips::ProbeMips;
use super::screen_pixels::ScreenPixels;

/// The screen's light in camera RGB: `M D` (per unit showable value) and the black.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenLight {
    /// `M D`: camera counts/s per unit showable value of each primary.
    pub camera_from_showable: [[f64; 3]; 3],
    /// `M g(0)`: the black light's camera RGB, counts/s.
    pub black_rgb: [f64; 3],
}

/// Where the light is predicted: normals at the object's reference point (rig frame),
/// and every `stride_px`-th pixel a side standing for the `stride_px²` around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSamples<'a> {
    pub normals_world: &'a [[f64; 3]],
    pub stride_px: u32,
}

/// `E_{l,L}(n)` per region, level index and normal, RGB; the black's per normal.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelLight {
    /// `[region][level index][normal]` → camera RGB irradiance (counts/s · sr).
    pub lit: Vec<Vec<Vec<[f64; 3]>>>,
    /// `[normal]` → the black light's camera RGB irradiance.
    pub black: Vec<[f64; 3]>,
    /// `[region][level index]` → pixels that show anything there, every pixel counted
    /// (0: the pair is empty at this pose and is not captured).
    pub lit_pixels: Vec<Vec<u64>>,
}

/// The light is summed on the samples' stride grid; the occupancy counts every pixel.
pub fn level_light(
    screen: &ScreenPixels,
    setup: &ComposeSetup,
    pose: &FramePose,
    mips: &ProbeMips,
    mask: Option<&[u8]>,
    light: &ScreenLight,
    samples: LightSamples<'_>,
) -> Result<LevelLight, ComposeError> {
    let (normals_world, stride) = (samples.normals_world, samples.stride_px);
    if setup.regions.len() != screen.regions.count() {
        return Err(ComposeError::RegionCount { found: setup.regions.len(), regions: screen.regions.count() });
    }
    let n = (screen.width * screen.height) as usize;
    if let Some(m) = mask {
        if m.len() != n {
            return Err(ComposeError::Length { what: "window mask", found: m.len(), expected: n });
        }
    }
    let stride = stride.max(1);
    let levels = setup.range.count();
    let mut lit = vec![vec![vec![[0.0; 3]; normals_world.len()]; levels]; setup.regions.len()];
    let mut black = vec![[0.0; 3]; normals_world.len()];
    let mut lit_pixels = vec![vec![0u64; levels]; setup.regions.len()];
    let o = pose.object_point_world_m.map(f64::from);
    let weight_px = f64::from(stride * stride);
    let m = &light.camera_from_showable;
    for y in 0..screen.height {
        for x in 0..screen.width {
            let i = (y * screen.width + x) as usize;
            // Occupancy is exact (every pixel); the light is summed on the stride grid.
            let on_grid = x % stride == 0 && y % stride == 0;
            let q = pixel_value(i, screen, setup, pose, mips, mask);
            if !on_grid && q.is_none() {
                continue;
            }
            let split = q.map(|q| split_pixel(q, setup));
            let region = screen.region[i] as usize;
            if let Some(split) = &split {
                for (li, count) in lit_pixels[region].iter_mut().enumerate() {
                    if split.iter().any(|s| s.drive[li] > 0) {
                        *count += 1;
                    }
                }
            }
            if !on_grid {
                continue;
            }
            let (s, gain) = (screen.point_m[i].map(f64::from), f64::from(screen.gain[i]));
            if !(gain > 0.0) || !s[0].is_finite() {
                continue;
            }
            let r = [s[0] - o[0], s[1] - o[1], s[2] - o[2]];
            let dist2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            let rn = r.map(|c| c / dist2.sqrt());
            let a = screen.area_m2[i].map(f64::from);
            let pixel_sr = (a[0] * rn[0] + a[1] * rn[1] + a[2] * rn[2]).abs() / dist2 * weight_px;
            let cosines: Vec<f64> = normals_world.iter().map(|nw| (nw[0] * rn[0] + nw[1] * rn[1] + nw[2] * rn[2]).max(0.0) * pixel_sr * gain).collect();
            for (k, c) in cosines.iter().enumerate() {
                for ch in 0..3 {
                    black[k][ch] += light.black_rgb[ch] * c;
                }
            }
            // Masked or showing nothing: only its black.
            let Some(split) = split else { continue };
            for (li, level_light) in lit[region].iter_mut().enumerate() {
                let shown = [0, 1, 2].map(|p| f64::from(setup.showable.value(p, split[p].drive[li])));
                if shown == [0.0; 3] {
                    continue;
                }
                let rgb = [0, 1, 2].map(|ch| m[ch][0] * shown[0] + m[ch][1] * shown[1] + m[ch][2] * shown[2]);
                for (k, c) in cosines.iter().enumerate() {
                    for ch in 0..3 {
                        level_light[k][ch] += rgb[ch] * c;
                    }
                }
            }
        }
    }
    Ok(LevelLight { lit, black, lit_pixels })
}
