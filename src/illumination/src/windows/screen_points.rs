//! `s(p)`: the 3-D screen point in `W` of each projector pixel, from a calibrated
//! [`ScreenGeometry`], a callback, or (for the twin, where the geometry is known) the
//! projector's pinhole model intersected with the screen.

use super::lit_screen::LitScreen;
use nalgebra::{Isometry3, Point2, Point3, Vector3};
use vilcap_scene::calibration::ScreenGeometry;
use vilcap_scene::world::Intrinsics;

/// Where each projector pixel lands on the screen. Pixels are addressed by column
/// `x_px` and row `y_px`; `None` where a pixel misses the screen.
pub trait ScreenPoints {
    fn size_px(&self) -> (u32, u32);
    fn screen_point_m(&self, x_px: u32, y_px: u32) -> Option<Point3<f64>>;
}

/// Calibration's convention: pixel centres at integer coordinates.
impl ScreenPoints for ScreenGeometry {
    fn size_px(&self) -> (u32, u32) {
        (self.projector_width_px, self.projector_height_px)
    }
    fn screen_point_m(&self, x_px: u32, y_px: u32) -> Option<Point3<f64>> {
        ScreenGeometry::screen_point_m(self, Point2::new(x_px as f64, y_px as f64))
    }
}

/// `s(p)` from a closure.
pub struct ScreenPointsFn<F: Fn(u32, u32) -> Option<Point3<f64>>> {
    pub width_px: u32,
    pub height_px: u32,
    pub point: F,
}

impl<F: Fn(u32, u32) -> Option<Point3<f64>>> ScreenPoints for ScreenPointsFn<F> {
    fn size_px(&self) -> (u32, u32) {
        (self.width_px, self.height_px)
    }
    fn screen_point_m(&self, x_px: u32, y_px: u32) -> Option<Point3<f64>> {
        (self.point)(x_px, y_px)
    }
}

/// A pinhole projector (the rig file's `Intrinsics`: pixel centres at integer + 0.5)
/// throwing onto a known screen: `s(p)` is where the pixel's ray first meets it.
#[derive(Debug, Clone)]
pub struct ProjectedScreen {
    pub world_from_projector: Isometry3<f64>,
    pub intrinsics: Intrinsics,
    pub width_px: u32,
    pub height_px: u32,
    pub screen: LitScreen,
}

impl ScreenPoints for ProjectedScreen {
    fn size_px(&self) -> (u32, u32) {
        (self.width_px, self.height_px)
    }
    fn screen_point_m(&self, x_px: u32, y_px: u32) -> Option<Point3<f64>> {
        let k = &self.intrinsics;
        let local = Vector3::new((x_px as f64 + 0.5 - k.cx_px) / k.fx_px, (y_px as f64 + 0.5 - k.cy_px) / k.fy_px, 1.0);
        let direction = (self.world_from_projector.rotation * local).normalize();
        let centre = Point3::from(self.world_from_projector.translation.vector);
        self.screen.hit(&centre, &direction).map(|h| h.point_m)
    }
}
