//! The screen as the light: per projector pixel, the camera-RGB radiance it emits
//! toward the object (Lambertian screen, so toward any direction),
//!
//! ```text
//! L_s(p) = S[ G(p) · M · g(v(p)) + L_black(p) + L_flare(p) ]
//! G(p)       = ρ(s(p)) · Ā / A(p) · (1 − c(p))
//!              (A: the pixel's footprint area, Ā their mean; c: the share a baffle
//!              intercepts before the screen, intercept.rs)
//! L_black(p) = G(p) · M · leak             (black switch)
//! L_flare(p) = k_flare · G(p) · mean_q M · g(v(q))   (flare switch)
//! S          = (1 − a) I + a · blur_σ      (spreading switch; within each panel)
//! ```
//!
//! Equal flux per pixel, so G carries keystone and fall-off. Pixels off the screen,
//! and pixels wholly intercepted, emit nothing on it. The flare's mean is over every
//! projector pixel at its drive, intercepted ones included: the flare forms in the lens,
//! before the baffle. The rig-ideal input skips all of this: its radiance is given.

use std::sync::Arc;

use vilcap_scene::calibration::Channel;
use vilcap_scene::calibration::DRIVE_LEVELS;

use super::error::{invalid, RigError};
use super::intercept::covered_share;
use super::screen::{reflectance_at, ScreenFootprints};
use super::vecm::inv_point;
use super::world::RigWorld;

/// What the projector is told to show.
#[derive(Debug, Clone, PartialEq)]
pub enum DriveFrame {
    /// One drive value (RGB in [0, 1]) on every pixel.
    Uniform([f64; 3]),
    /// One per projector pixel, row-major.
    Image { width_px: u32, height_px: u32, drive_rgb: Vec<[f64; 3]> },
}

/// Per projector pixel, camera-RGB radiance (relative units), with the footprints.
#[derive(Debug, Clone)]
pub struct ScreenRadiance {
    pub footprints: Arc<ScreenFootprints>,
    /// Row-major; zero where a pixel misses the screen.
    pub radiance_rel: Vec<[f64; 3]>,
}

impl ScreenRadiance {
    pub fn width_px(&self) -> u32 {
        self.footprints.width_px
    }
    pub fn height_px(&self) -> u32 {
        self.footprints.height_px
    }
    pub fn at(&self, x: u32, y: u32) -> [f64; 3] {
        if x >= self.width_px() || y >= self.height_px() {
            return [0.0; 3];
        }
        self.radiance_rel[(y * self.width_px() + x) as usize]
    }

    /// Rig-ideal: the intended screen radiance given directly (no g, M, black, flare or
    /// spreading). Refuses a wrong size and negative or non-finite values.
    pub fn intended(footprints: Arc<ScreenFootprints>, radiance_rel: Vec<[f64; 3]>) -> Result<ScreenRadiance, RigError> {
        let (w, h) = (footprints.width_px, footprints.height_px);
        if radiance_rel.len() != (w * h) as usize {
            return Err(invalid("radiance_rel", radiance_rel.len(), format!("needs one value per projector pixel ({w} × {h} = {})", w * h)));
        }
        if let Some(i) = radiance_rel.iter().position(|v| !v.iter().all(|c| c.is_finite() && *c >= 0.0)) {
            return Err(invalid(format!("radiance_rel[{i}]"), radiance_rel[i], "screen radiance is finite and ≥ 0"));
        }
        let radiance_rel = radiance_rel.iter().zip(&footprints.pixels).map(|(l, f)| if f.is_some() { *l } else { [0.0; 3] }).collect();
        Ok(ScreenRadiance { footprints, radiance_rel })
    }
}

/// G(p) for every pixel (0 off the screen and where the projector's light is wholly
/// intercepted; scaled by the share that is not, where it is partly).
pub fn flat_field(world: &RigWorld, footprints: &ScreenFootprints) -> Vec<f64> {
    let covered = covered_share(&world.projector.intercepted, footprints.width_px, footprints.height_px);
    footprints
        .pixels
        .iter()
        .zip(&covered)
        .map(|(f, c)| match f {
            Some(f) if f.full_area_m2 > 0.0 => {
                let panel = &world.screen.panels[f.panel as usize];
                let q = inv_point(&panel.world_from_panel, f.centre_m);
                let g = reflectance_at(&world.screen.reflectance, f.panel as usize, [q[0], q[1]]) * footprints.mean_full_area_m2 / f.full_area_m2;
                g * (1.0 - c)
            }
            _ => 0.0,
        })
        .collect()
}

fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// Segments of M g per projector channel: M g(v) = Σ_c base_c[k_c] + f_c · slope_c[k_c]
/// with x_c = 255 v_c, k_c = min(⌊x_c⌋, 254), f_c = x_c − k_c (g is linear between its
/// table entries, so this is `M · g(v)` exactly up to rounding).
/// Per table segment k: (M col · g_k, M col · (g_{k+1} − g_k)).
type Segments = Box<[([f64; 3], [f64; 3]); DRIVE_LEVELS - 1]>;

#[derive(Debug)]
struct ResponseTable {
    segments: [Segments; 3],
}

impl ResponseTable {
    fn new(world: &RigWorld) -> ResponseTable {
        let p = &world.projector;
        let m = &p.mixing_camera_from_projector;
        let channels = [Channel::Red, Channel::Green, Channel::Blue];
        let segments = [0, 1, 2].map(|c| {
            let t = p.response.table(channels[c]);
            let col = |v: f64| [0, 1, 2].map(|r| m[r][c] * v);
            Box::new(std::array::from_fn(|k| (col(t[k]), col(t[k + 1] - t[k]))))
        });
        ResponseTable { segments }
    }

    #[inline(always)]
    fn mixed(&self, v: [f64; 3]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (c, seg) in self.segments.iter().enumerate() {
            let x = v[c].clamp(0.0, 1.0) * 255.0;
            // x ≥ 0, so the cast is ⌊x⌋ (and needs no libm call).
            let k = (x as usize).min(DRIVE_LEVELS - 2);
            let (b, s) = &seg[k];
            let f = x - k as f64;
            for r in 0..3 {
                out[r] += b[r] + f * s[r];
            }
        }
        out
    }
}

/// What every frame's L_s reuses (per rig): the response segments, the spreading's
/// tables and S[G], the spread flat field, so a uniform frame is
/// `S[G](p) · (M g(v) + M leak + k_flare M g(v))`.
#[derive(Debug)]
pub(crate) struct ScreenTables {
    response: ResponseTable,
    spread: Option<super::spread::SpreadTables>,
    /// S[G] (G where spreading is off).
    spread_gain: Vec<f64>,
    /// A frame's M g(v) in f32 (spreading on), reused across frames.
    light: super::render::Scratch<f32>,
    /// A corner screen's wall-to-wall light (interwall.rs), where the paths take it.
    pub(crate) interwall: Option<super::interwall::InterwallTables>,
}

impl ScreenTables {
    pub(crate) fn new(world: &RigWorld, footprints: &ScreenFootprints, gain: &[f64]) -> ScreenTables {
        let s = &world.screen.spreading;
        let spread = (s.enabled && s.fraction_rel > 0.0 && footprints.mean_full_area_m2 > 0.0)
            .then(|| super::spread::SpreadTables::new(footprints, gain, s.sigma_m / footprints.mean_full_area_m2.sqrt(), s.fraction_rel));
        let spread_gain = spread.as_ref().map_or_else(|| gain.to_vec(), |t| t.spread_gain().to_vec());
        let interwall = super::interwall::InterwallTables::new(world, footprints);
        ScreenTables { response: ResponseTable::new(world), spread, spread_gain, light: Default::default(), interwall }
    }
}

/// L_s for a drive frame (module doc).
pub fn screen_radiance(world: &RigWorld, footprints: &Arc<ScreenFootprints>, gain: &[f64], frame: &DriveFrame) -> Result<ScreenRadiance, RigError> {
    screen_radiance_with(world, footprints, gain, &ScreenTables::new(world, footprints, gain), frame)
}

/// `screen_radiance` with the rig's tables. Rows are split over threads; every pixel
/// is computed alone and the flare's mean is summed per row, then in row order, so the
/// result does not depend on the thread count.
pub(crate) fn screen_radiance_with(world: &RigWorld, footprints: &Arc<ScreenFootprints>, gain: &[f64], tables: &ScreenTables, frame: &DriveFrame) -> Result<ScreenRadiance, RigError> {
    use super::render::{par_chunks, par_chunks_with};
    let (w, h) = (footprints.width_px, footprints.height_px);
    let n = (w * h) as usize;
    let check = |i: usize, v: &[f64; 3]| {
        if v.iter().all(|c| (0.0..=1.0).contains(c)) {
            Ok(())
        } else {
            Err(invalid(format!("drive_rgb[{i}]"), v, "drive values are in [0, 1]"))
        }
    };
    let p = &world.projector;
    let m = &p.mixing_camera_from_projector;
    let black = if p.black_enabled { mat_vec(m, p.black_leak_rel) } else { [0.0; 3] };
    let flare_of = |mean: [f64; 3]| if p.flare.enabled { mean.map(|c| c * p.flare.fraction_rel) } else { [0.0; 3] };
    let mut radiance = match frame {
        DriveFrame::Uniform(v) => {
            check(0, v)?;
            // S is linear and the light is G(p) times one colour: S[G] times it.
            let light = tables.response.mixed(*v);
            let flare = flare_of(light);
            let colour: [f64; 3] = [0, 1, 2].map(|c| light[c] + black[c] + flare[c]);
            let mut radiance = vec![[0.0; 3]; n];
            par_chunks(&mut radiance, w as usize, 0, |y, row| {
                for (out, g) in row.iter_mut().zip(&tables.spread_gain[y * w as usize..]) {
                    *out = [g * colour[0], g * colour[1], g * colour[2]];
                }
            });
            radiance
        }
        DriveFrame::Image { width_px, height_px, drive_rgb } => {
            if (*width_px, *height_px) != (w, h) || drive_rgb.len() != n {
                return Err(RigError::Size { what: "drive frame", got_w: *width_px, got_h: *height_px, want_w: w, want_h: h });
            }
            let wu = w as usize;
            let bad_in = |y: usize| drive_rgb[y * wu..(y + 1) * wu].iter().position(|v| !v.iter().all(|c| (0.0..=1.0).contains(c))).map(|x| y * wu + x);
            let in_range = |v: &[f64; 3]| (v[0] >= 0.0) & (v[0] <= 1.0) & (v[1] >= 0.0) & (v[1] <= 1.0) & (v[2] >= 0.0) & (v[2] <= 1.0);
            let sum = |a: &mut [f64; 3], l: [f64; 3]| {
                for c in 0..3 {
                    a[c] += l[c];
                }
            };
            // Per row: the first out-of-range drive value and the row's sum of M g(v)
            // (for the flare), and l = M g(v) (f64 without spreading, f32 with it: the
            // spread frame's L then carries f32 rounding, ~1e-7 of L).
            let mut rows = vec![(None, [0.0; 3]); h as usize];
            let mut radiance = vec![[0.0; 3]; n];
            let mut light = Vec::new();
            match &tables.spread {
                None => par_chunks_with(&mut radiance, wu, &mut rows, 0, |y, row, record| {
                    let mut ok = true;
                    for (out, v) in row.iter_mut().zip(&drive_rgb[y * wu..]) {
                        ok &= in_range(v);
                        *out = tables.response.mixed(*v);
                        sum(&mut record.1, *out);
                    }
                    record.0 = if ok { None } else { bad_in(y) };
                }),
                Some(_) => {
                    light = tables.light.take(3 * n);
                    par_chunks_with(&mut light, 3 * wu, &mut rows, 0, |y, row, record| {
                        let mut ok = true;
                        for (out, v) in row.chunks_exact_mut(3).zip(&drive_rgb[y * wu..]) {
                            ok &= in_range(v);
                            let l = tables.response.mixed(*v);
                            for c in 0..3 {
                                out[c] = l[c] as f32;
                            }
                            sum(&mut record.1, l);
                        }
                        record.0 = if ok { None } else { bad_in(y) };
                    })
                }
            }
            if let Some(i) = rows.iter().find_map(|r| r.0) {
                check(i, &drive_rgb[i])?;
            }
            let total = rows.iter().fold([0.0; 3], |mut a, r| {
                sum(&mut a, r.1);
                a
            });
            let flare = flare_of(total.map(|s| s / n as f64));
            let offset: [f64; 3] = [0, 1, 2].map(|c| black[c] + flare[c]);
            match &tables.spread {
                None => par_chunks(&mut radiance, wu, 0, |y, row| {
                    for (out, gp) in row.iter_mut().zip(&gain[y * wu..(y + 1) * wu]) {
                        let l = *out;
                        for c in 0..3 {
                            out[c] = gp * (l[c] + black[c] + flare[c]);
                        }
                    }
                }),
                Some(t) => t.frame(&light, gain, offset, &mut radiance),
            }
            tables.light.put(light);
            radiance
        }
    };
    if let Some(t) = &tables.interwall {
        t.add_bounces(&mut radiance, w as usize);
    }
    Ok(ScreenRadiance { footprints: footprints.clone(), radiance_rel: radiance })
}
