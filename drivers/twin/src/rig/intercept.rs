//! Projector light intercepted before the screen: a baffle in front of the lens sends
//! some pixels' light onto a witness card instead (the frame code's cells). Their light
//! leaves the lens — it is in the flare, which forms inside the lens — but never lands
//! on the screen, so never on the object. A pixel's screen gain is scaled by the share
//! of it no rectangle covers: `G'(p) = G(p) · (1 − covered(p))`.
//!
//! Coverage is fractional because a decimated projector (the dry run's 4×) may cut a
//! cell's edge through a coarse pixel; the coarse pixel then sends `1 − covered` of its
//! light to the screen.

use super::error::{invalid, RigError};

/// A rectangle of the projector's pixel grid, `[x0, x1) × [y0, y1)` in pixel-index
/// units: pixel (x, y) is the unit square `[x, x + 1) × [y, y + 1)` (not the pinhole's
/// coordinates, whose pixel centres are at integers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterceptedRect {
    pub x0_px: f64,
    pub y0_px: f64,
    pub x1_px: f64,
    pub y1_px: f64,
}

impl InterceptedRect {
    /// Its overlap with pixel (x, y), in pixels (0 to 1).
    fn overlap_px(&self, x: u32, y: u32) -> f64 {
        let (x, y) = (x as f64, y as f64);
        let w = (self.x1_px.min(x + 1.0) - self.x0_px.max(x)).max(0.0);
        let h = (self.y1_px.min(y + 1.0) - self.y0_px.max(y)).max(0.0);
        w * h
    }

    pub(crate) fn validate(&self, field: &str) -> Result<(), RigError> {
        let finite = [self.x0_px, self.y0_px, self.x1_px, self.y1_px].iter().all(|v| v.is_finite());
        if !(finite && self.x0_px < self.x1_px && self.y0_px < self.y1_px) {
            return Err(invalid(field, self, "a rectangle needs finite corners with x0 < x1 and y0 < y1"));
        }
        Ok(())
    }
}

/// Per pixel (row-major, `width × height`), the share the rectangles cover, at most 1
/// (overlapping rectangles do not block more than the whole pixel).
pub fn covered_share(rects: &[InterceptedRect], width_px: u32, height_px: u32) -> Vec<f64> {
    let mut share = vec![0.0; (width_px as usize) * (height_px as usize)];
    for r in rects {
        // Only the pixels the rectangle touches, clipped to the grid.
        let clip = |lo: f64, hi: f64, n: u32| ((lo.floor().max(0.0) as u32).min(n), (hi.ceil().max(0.0) as u32).min(n));
        let (x0, x1) = clip(r.x0_px, r.x1_px, width_px);
        let (y0, y1) = clip(r.y0_px, r.y1_px, height_px);
        for y in y0..y1 {
            for x in x0..x1 {
                let s = &mut share[(y * width_px + x) as usize];
                *s = (*s + r.overlap_px(x, y)).min(1.0);
            }
        }
    }
    share
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_is_the_overlap_area_clipped_to_the_grid_and_to_one() {
        let r = InterceptedRect { x0_px: 0.5, y0_px: 1.0, x1_px: 2.0, y1_px: 1.25 };
        let s = covered_share(&[r], 3, 3);
        assert_eq!(s, vec![0.0, 0.0, 0.0, 0.125, 0.25, 0.0, 0.0, 0.0, 0.0]);
        // Off the grid on the left and overlapping itself: clipped, never above 1.
        let big = InterceptedRect { x0_px: -4.0, y0_px: -4.0, x1_px: 1.0, y1_px: 1.0 };
        let s = covered_share(&[big, big], 2, 2);
        assert_eq!(s, vec![1.0, 0.0, 0.0, 0.0]);
        assert!(InterceptedRect { x0_px: 1.0, y0_px: 0.0, x1_px: 1.0, y1_px: 1.0 }.validate("r").is_err());
        assert!(InterceptedRect { x0_px: 0.0, y0_px: f64::NAN, x1_px: 1.0, y1_px: 1.0 }.validate("r").is_err());
    }
}
