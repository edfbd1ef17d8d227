//! What the compositing needs of each projector pixel, computed once per rig: its 3-D
//! screen point `s(p)`, the area vector of its footprint (for the solid angle it
//! subtends at the object), the screen flat field `G(p)` and its multiplexing region.

use nalgebra::Point2;
use vilcap_scene::calibration::{FlatField, ScreenGeometry};

use super::frame::ComposeError;

/// Regions on a grid of the projector image: region `row · columns + column`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegionGrid {
    pub columns: u32,
    pub rows: u32,
}

impl RegionGrid {
    pub fn count(&self) -> usize {
        (self.columns * self.rows) as usize
    }

    pub fn region_of(&self, x: u32, y: u32, width: u32, height: u32) -> u32 {
        let column = (u64::from(x) * u64::from(self.columns) / u64::from(width)) as u32;
        let row = (u64::from(y) * u64::from(self.rows) / u64::from(height)) as u32;
        row * self.columns + column
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ScreenPixels {
    pub width: u32,
    pub height: u32,
    /// `s(p)` in the rig frame, metres; NaN where the pixel misses the screen.
    pub point_m: Vec<[f32; 3]>,
    /// `∂s/∂x × ∂s/∂y` for one pixel step, m² (its length the footprint's area).
    pub area_m2: Vec<[f32; 3]>,
    /// `G(p)`; 0 where the pixel cannot light the object.
    pub gain: Vec<f32>,
    pub region: Vec<u32>,
    pub regions: RegionGrid,
}

impl ScreenPixels {
    /// From the calibrated screen (and its flat field, 1 where none is given).
    pub fn from_calibration(screen: &ScreenGeometry, flat: Option<&FlatField>, regions: RegionGrid) -> Result<ScreenPixels, ComposeError> {
        let (w, h) = (screen.projector_width_px, screen.projector_height_px);
        if regions.columns == 0 || regions.rows == 0 || regions.columns > w || regions.rows > h {
            return Err(ComposeError::Regions { columns: regions.columns, rows: regions.rows, width: w, height: h });
        }
        if let Some(f) = flat {
            if (f.map.width_px, f.map.height_px) != (w, h) {
                return Err(ComposeError::FlatFieldSize { width: f.map.width_px, height: f.map.height_px, projector_width: w, projector_height: h });
            }
        }
        let n = (w * h) as usize;
        let mut out = ScreenPixels {
            width: w,
            height: h,
            point_m: Vec::with_capacity(n),
            area_m2: Vec::with_capacity(n),
            gain: Vec::with_capacity(n),
            region: Vec::with_capacity(n),
            regions,
        };
        let at = |x: f64, y: f64| screen.screen_point_m(Point2::new(x, y)).map(|p| p.coords);
        for y in 0..h {
            for x in 0..w {
                let (xf, yf) = (f64::from(x), f64::from(y));
                let centre = at(xf, yf);
                // Half a pixel either way, on the pixel's own plane (a corner screen's
                // fold is never differenced across: fall back to one side).
                let dx = match (at(xf + 0.5, yf), at(xf - 0.5, yf)) {
                    (Some(a), Some(b)) if same_plane(screen, x, y, xf + 0.5, xf - 0.5, yf, yf) => Some(a - b),
                    _ => centre.zip(at(xf + 1.0, yf)).map(|(c, a)| a - c),
                };
                let dy = match (at(xf, yf + 0.5), at(xf, yf - 0.5)) {
                    (Some(a), Some(b)) if same_plane(screen, x, y, xf, xf, yf + 0.5, yf - 0.5) => Some(a - b),
                    _ => centre.zip(at(xf, yf + 1.0)).map(|(c, a)| a - c),
                };
                let gain = flat.and_then(|f| f.gain_at(x, y)).unwrap_or(1.0);
                match (centre, dx, dy) {
                    (Some(c), Some(dx), Some(dy)) => {
                        let a = dx.cross(&dy);
                        out.point_m.push([c.x as f32, c.y as f32, c.z as f32]);
                        out.area_m2.push([a.x as f32, a.y as f32, a.z as f32]);
                        out.gain.push(gain);
                    }
                    _ => {
                        out.point_m.push([f32::NAN; 3]);
                        out.area_m2.push([0.0; 3]);
                        out.gain.push(0.0);
                    }
                }
                out.region.push(regions.region_of(x, y, w, h));
            }
        }
        Ok(out)
    }
}

fn same_plane(screen: &ScreenGeometry, x: u32, y: u32, xa: f64, xb: f64, ya: f64, yb: f64) -> bool {
    let own = screen.plane_of(Point2::new(f64::from(x), f64::from(y)));
    screen.plane_of(Point2::new(xa, ya)) == own && screen.plane_of(Point2::new(xb, yb)) == own
}
