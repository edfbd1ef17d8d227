//! The screen's geometry and reflectance, and the footprint of every projector pixel on
//! it (frame-independent, computed once per world).
//!
//! A pixel's footprint is its square [x ± ½] × [y ± ½] sent through the projector's
//! pinhole onto a panel's plane (a quadrilateral: keystone), clipped to the panel's
//! rectangle. A pixel belongs to the panel where its clipped area is largest (on a
//! corner screen a pixel straddling the fold keeps only its larger part: a strip one
//! pixel wide along the fold loses the rest). A pixel whose footprint misses every
//! panel, or whose centre ray is blocked by a camera body first, emits nothing.
//! The beam is not shadowed by the object or the mirror sphere (not modelled).

use super::polygon::{area_centroid, clip_to_rect};
use super::vecm::{add_scaled, dot, inv_point, mix64, point, sub, unit_from, vector};
use super::world::{BoxOccluder, RigWorld, ScreenPanel, ScreenReflectance};
use crate::geometry::Camera;

/// Where a projector pixel's light lands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    pub panel: u8,
    /// Centroid of the clipped footprint, W.
    pub centre_m: [f64; 3],
    /// The panel's normal (toward the object).
    pub normal: [f64; 3],
    /// Area of the clipped footprint: what emits.
    pub area_m2: f64,
    /// Area of the whole quad: what the pixel's flux is spread over (irradiance).
    pub full_area_m2: f64,
    /// The unclipped quad's corners, W, in the order (x−½, y−½), (x+½, y−½),
    /// (x+½, y+½), (x−½, y+½).
    pub corners_m: [[f64; 3]; 4],
}

/// Footprints of all projector pixels, row-major.
#[derive(Debug, Clone)]
pub struct ScreenFootprints {
    pub width_px: u32,
    pub height_px: u32,
    pub pixels: Vec<Option<Footprint>>,
    /// The mean `full_area_m2` over pixels on the screen: G's reference area.
    pub mean_full_area_m2: f64,
}

impl ScreenFootprints {
    pub fn at(&self, x: u32, y: u32) -> Option<&Footprint> {
        if x >= self.width_px || y >= self.height_px {
            return None;
        }
        self.pixels[(y * self.width_px + x) as usize].as_ref()
    }
}

/// Panel-plane intersection: (t, plane coordinates), t > 0 only.
pub(crate) fn hit_panel_plane(panel: &ScreenPanel, origin: [f64; 3], dir: [f64; 3]) -> Option<(f64, [f64; 2])> {
    let o = inv_point(&panel.world_from_panel, origin);
    let d = super::vecm::inv_vector(&panel.world_from_panel, dir);
    if d[2].abs() < 1e-300 {
        return None;
    }
    let t = -o[2] / d[2];
    (t > 0.0 && t.is_finite()).then(|| (t, [o[0] + t * d[0], o[1] + t * d[1]]))
}

pub(crate) fn inside_panel(panel: &ScreenPanel, q: [f64; 2]) -> bool {
    q[0].abs() <= 0.5 * panel.width_m && q[1].abs() <= 0.5 * panel.height_m
}

/// The nearest panel a ray hits inside its rectangle: (panel, t, plane coordinates).
pub(crate) fn hit_screen(panels: &[ScreenPanel], origin: [f64; 3], dir: [f64; 3]) -> Option<(usize, f64, [f64; 2])> {
    let mut best: Option<(usize, f64, [f64; 2])> = None;
    for (i, p) in panels.iter().enumerate() {
        if let Some((t, q)) = hit_panel_plane(p, origin, dir) {
            if inside_panel(p, q) && best.is_none_or(|b| t < b.1) {
                best = Some((i, t, q));
            }
        }
    }
    best
}

pub(crate) fn panel_point(panel: &ScreenPanel, q: [f64; 2]) -> [f64; 3] {
    point(&panel.world_from_panel, [q[0], q[1], 0.0])
}

pub(crate) fn panel_normal(panel: &ScreenPanel) -> [f64; 3] {
    vector(&panel.world_from_panel, [0.0, 0.0, 1.0])
}

/// ρ at plane coordinates `q` of panel `panel` (see `ScreenReflectance`).
pub fn reflectance_at(r: &ScreenReflectance, panel: usize, q: [f64; 2]) -> f64 {
    let cell = |size: f64, salt: u64| {
        let (i, j) = ((q[0] / size).floor() as i64, (q[1] / size).floor() as i64);
        let h = mix64(r.seed ^ mix64(salt ^ mix64((panel as u64) ^ mix64(i as u64 ^ mix64(j as u64)))));
        2.0 * unit_from(h) - 1.0
    };
    let t = 0.6 * cell(r.fine_cell_m, 1) + 0.4 * cell(r.coarse_cell_m, 2);
    r.mean_rel * (1.0 + r.texture_amplitude_rel * t)
}

/// Slab test of a ray against an oriented box: the entry distance, if within (0, max_t).
pub(crate) fn hit_box(b: &BoxOccluder, origin: [f64; 3], dir: [f64; 3], max_t: f64) -> Option<f64> {
    let o = inv_point(&b.world_from_box, origin);
    let d = super::vecm::inv_vector(&b.world_from_box, dir);
    let (mut lo, mut hi) = (0.0f64, max_t);
    for k in 0..3 {
        let h = b.half_extents_m[k];
        if d[k].abs() < 1e-300 {
            if o[k].abs() > h {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((-h - o[k]) / d[k], (h - o[k]) / d[k]);
        lo = lo.max(t0.min(t1));
        hi = hi.min(t0.max(t1));
        if lo > hi {
            return None;
        }
    }
    (lo > 0.0 && lo < max_t).then_some(lo)
}

/// Footprints of every projector pixel of `world`.
pub fn compute_footprints(world: &RigWorld) -> ScreenFootprints {
    let pin: &Camera = &world.projector.pinhole;
    let (w, h) = (pin.width_px, pin.height_px);
    let panels = &world.screen.panels;
    let bodies: Vec<BoxOccluder> = world.cameras.iter().filter_map(|c| c.body.clone()).collect();
    let centre = pin.centre_m();
    // Plane coordinates of the pixel-corner grid, per panel (None behind the plane).
    let corner_dir = |x: f64, y: f64| pin.ray_through_pixel(x, y).map(|r| r.dir).ok();
    let grids: Vec<Vec<Option<[f64; 2]>>> = panels
        .iter()
        .map(|p| {
            let mut g = Vec::with_capacity(((w + 1) * (h + 1)) as usize);
            for j in 0..=h {
                for i in 0..=w {
                    g.push(corner_dir(i as f64 - 0.5, j as f64 - 0.5).and_then(|d| hit_panel_plane(p, centre, d)).map(|(_, q)| q));
                }
            }
            g
        })
        .collect();
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut best: Option<Footprint> = None;
            for (k, p) in panels.iter().enumerate() {
                let g = &grids[k];
                let at = |i: u32, j: u32| g[(j * (w + 1) + i) as usize];
                let (Some(a), Some(b), Some(c), Some(d)) = (at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1)) else { continue };
                let quad = [a, b, c, d];
                let (full, _) = area_centroid(&quad);
                let clipped = clip_to_rect(&quad, [-0.5 * p.width_m, -0.5 * p.height_m], [0.5 * p.width_m, 0.5 * p.height_m]);
                let (area, cen) = area_centroid(&clipped);
                let (area, full) = (area.abs(), full.abs());
                let Some(cen) = cen else { continue };
                if area > 0.0 && best.is_none_or(|b| area > b.area_m2) {
                    best = Some(Footprint {
                        panel: k as u8,
                        centre_m: panel_point(p, cen),
                        normal: panel_normal(p),
                        area_m2: area,
                        full_area_m2: full,
                        corners_m: quad.map(|q| panel_point(p, q)),
                    });
                }
            }
            // A camera body between the projector and the screen shadows the pixel.
            if let Some(f) = best {
                let to = sub(f.centre_m, centre);
                let dist = dot(to, to).sqrt();
                let dir = add_scaled([0.0; 3], to, 1.0 / dist);
                if bodies.iter().any(|b| hit_box(b, centre, dir, dist).is_some()) {
                    best = None;
                }
            }
            pixels.push(best);
        }
    }
    let on: Vec<f64> = pixels.iter().flatten().map(|f| f.full_area_m2).collect();
    let mean_full_area_m2 = if on.is_empty() { 0.0 } else { on.iter().sum::<f64>() / on.len() as f64 };
    ScreenFootprints { width_px: w, height_px: h, pixels, mean_full_area_m2 }
}
