//! `interwall_rel_error`: a corner screen's second-order light (one wall lit by the
//! other, interwall.rs) against an exact sum written independently of its blocks: at
//! sample pixels of each wall, `L₂(p) = ρ_c(p)/π · Σ_q L₁(q) · E_q(p)` over every pixel
//! `q` of the other wall, `E_q` the closed-form irradiance of `q`'s footprint quad
//! (Lambert's polygon formula) where the quad lies wholly on its wall, its point
//! kernel where it is clipped at the wall's edge. `L₁` is the frame's screen radiance
//! without the walls' light, `L₂` what path depth 2 adds to it.

use crate::rig::error::RigError;
use crate::rig::prepared::PreparedRig;
use crate::rig::radiance::DriveFrame;
use crate::rig::screen::reflectance_at;
use crate::rig::vecm::{dot, inv_point, norm, sub};
use crate::rig::world::{LightPaths, RigWorld, ScreenConfig};

use super::polygon_irradiance;

pub const INTERWALL_BOUND_REL: f64 = 0.01;

#[derive(Debug, Clone, PartialEq)]
pub struct InterwallCheck {
    /// Worst |L₂ − exact| / exact over the sample pixels (green) two blocks or more
    /// from the fold and from the walls' edges.
    pub interwall_rel_error: f64,
    /// The same, over sample pixels nearer the fold or an edge (the block blend's
    /// weak spot: there `E` turns within a block).
    pub near_fold_rel_error: f64,
    /// Mean L₂ / L₁ over the sample pixels (how much the walls add).
    pub second_order_share: f64,
    /// Mean L₃ / L₂ (depth 3 against depth 2).
    pub third_over_second: f64,
    pub samples: usize,
}

/// A 90° corner of two 0.7 × 0.91 m walls whose fold is 1.1 m from the object, the
/// default projector at 1/`decimation` of its resolution filling both.
pub fn corner_world(path_depth: u32, decimation: u32) -> Result<RigWorld, RigError> {
    let mut world = RigWorld::bare();
    world.projector = RigWorld::default_projector(1024 / decimation, 768 / decimation)?;
    world.screen = ScreenConfig::corner(0.7, 0.91, 1.1, std::f64::consts::FRAC_PI_2);
    world.light_paths = LightPaths { corner_interreflection: path_depth > 1, path_depth, ..LightPaths::default() };
    Ok(world)
}

pub fn interwall_check() -> Result<InterwallCheck, RigError> {
    let frame = DriveFrame::Uniform([1.0, 0.8, 0.6]);
    let direct = PreparedRig::new(corner_world(1, 2)?)?.screen_radiance(&frame)?;
    let two = PreparedRig::new(corner_world(2, 2)?)?;
    let second = two.screen_radiance(&frame)?;
    let third = PreparedRig::new(corner_world(3, 2)?)?.screen_radiance(&frame)?;
    let fp = two.footprints();
    let world = two.world();
    let (w, h) = (fp.width_px, fp.height_px);
    let fold_x = fold_column(fp);
    let mut samples = Vec::new();
    for sy in 0..5 {
        for sx in 0..9 {
            samples.push(((sx as f64 + 0.5) / 9.0 * w as f64) as u32 + ((sy as f64 + 0.5) / 5.0 * h as f64) as u32 * w);
        }
    }
    // Near the fold: 1 … 24 pixels either side, at three heights.
    for dx in [-24i64, -8, -3, 3, 8, 24] {
        for y in [h / 4, h / 2, 3 * h / 4] {
            let x = (fold_x as i64 + dx).clamp(0, w as i64 - 1) as u32;
            samples.push(y * w + x);
        }
    }
    let block = (w as f64 / 64.0).round().max(1.0);
    let (mut worst, mut worst_near, mut share, mut ratio, mut n) = (0.0f64, 0.0f64, 0.0, 0.0, 0usize);
    for &i in &samples {
        let Some(fp_p) = fp.pixels[i as usize].as_ref().filter(|f| f.area_m2 > 0.0) else { continue };
        let k = fp_p.panel as usize;
        let q = inv_point(&world.screen.panels[k].world_from_panel, fp_p.centre_m);
        let rho = reflectance_at(&world.screen.reflectance, k, [q[0], q[1]]) * world.screen.reflectance.channel_ratio_rel[1];
        let mut e = 0.0;
        for (j, f) in fp.pixels.iter().enumerate() {
            let Some(f) = f.as_ref().filter(|f| f.area_m2 > 0.0 && f.panel as usize != k) else { continue };
            let l = direct.radiance_rel[j][1];
            let d = sub(f.centre_m, fp_p.centre_m);
            if dot(fp_p.normal, d) <= 0.0 || -dot(f.normal, d) <= 0.0 {
                continue;
            }
            e += if f.area_m2 >= f.full_area_m2 * (1.0 - 1e-9) {
                polygon_irradiance(fp_p.centre_m, fp_p.normal, &f.corners_m, l)
            } else {
                let r = norm(d);
                l * f.area_m2 * dot(fp_p.normal, d) * -dot(f.normal, d) / (r * r * r * r)
            };
        }
        let exact = rho / std::f64::consts::PI * e;
        let got = second.radiance_rel[i as usize][1] - direct.radiance_rel[i as usize][1];
        let rel = (got - exact).abs() / exact;
        if near_edge(fp, i, (2.0 * block) as u32) {
            worst_near = worst_near.max(rel);
        } else {
            worst = worst.max(rel);
        }
        share += got / direct.radiance_rel[i as usize][1];
        ratio += (third.radiance_rel[i as usize][1] - second.radiance_rel[i as usize][1]) / got;
        n += 1;
    }
    Ok(InterwallCheck { interwall_rel_error: worst, near_fold_rel_error: worst_near, second_order_share: share / n as f64, third_over_second: ratio / n as f64, samples: n })
}

/// The column where the middle row changes wall.
fn fold_column(fp: &crate::rig::screen::ScreenFootprints) -> u32 {
    let (w, h) = (fp.width_px, fp.height_px);
    let y = h / 2;
    let panel = |x: u32| fp.pixels[(y * w + x) as usize].as_ref().map(|f| f.panel);
    (1..w).find(|&x| panel(x) != panel(x - 1) && panel(x).is_some() && panel(x - 1).is_some()).unwrap_or(w / 2)
}

/// Whether a pixel of another wall, or off the screen, lies within `r` pixels of `i`.
fn near_edge(fp: &crate::rig::screen::ScreenFootprints, i: u32, r: u32) -> bool {
    let (w, h) = (fp.width_px, fp.height_px);
    let (x, y) = (i % w, i / w);
    let panel = |j: u32| fp.pixels[j as usize].as_ref().filter(|f| f.area_m2 > 0.0).map(|f| f.panel);
    let own = panel(i);
    (y.saturating_sub(r)..=(y + r).min(h - 1)).any(|yy| (x.saturating_sub(r)..=(x + r).min(w - 1)).any(|xx| panel(yy * w + xx) != own))
        || x < r
        || y < r
        || x + r >= w
        || y + r >= h
}
