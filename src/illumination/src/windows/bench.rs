//! The bench figure `window_solid_angle_rel_error`: a window rasterised on the cube map,
//! against the exact solid angle of the screen it shows.
//!
//! Set-up: the 1.22 × 0.91 m screen of image-formation.md, 1 m from the object's
//! reference point on the normal through its centre, so its window is exactly
//! `4 asin(ab / √((a² + 4D²)(b² + 4D²)))` = 0.8695 sr. The board is turned by a generic
//! rotation (0.7 rad about (0.3, −0.5, 0.8)) so that the window's edges cross the cube
//! map's texel rows at no special angle, and the window is rasterised by the planning
//! code's own `rasterise_window` at [`BENCH_FACE_TEXELS`] texels per face edge.

use super::cube_map::CubeMap;
use super::lit_screen::LitScreen;
use super::occluders::Occluders;
use super::solid_angle::centred_rectangle_solid_angle_sr;
use super::window::{rasterise_window, WindowScene};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use vilcap_scene::world::ScreenPlane;

/// The direction map's resolution for plans and for the figure (≈ 0.7° texels).
pub const BENCH_FACE_TEXELS: usize = 128;
/// The bound the figure must stay within.
pub const WINDOW_SOLID_ANGLE_REL_ERROR_BOUND: f64 = 0.005;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSolidAngleFigure {
    pub face_texels: usize,
    pub rasterised_sr: f64,
    pub exact_sr: f64,
    pub rel_error: f64,
}

/// The figure with its parts (module doc), at `face_texels` per face edge.
pub fn window_solid_angle_figure(face_texels: usize) -> WindowSolidAngleFigure {
    let (width_m, height_m, distance_m) = (1.22, 0.91, 1.0);
    let plane = ScreenPlane {
        centre_m: [0.0, distance_m, 0.0],
        x_axis: [1.0, 0.0, 0.0],
        y_axis: [0.0, 0.0, 1.0],
        normal: [0.0, -1.0, 0.0],
        width_m,
        height_m,
    };
    let screen = LitScreen::from_planes(&[plane]).expect("a valid rectangle");
    let map = CubeMap::new(face_texels.clamp(1, super::cube_map::MAX_FACE_TEXELS)).expect("a size in range");
    // Board origin at the reference point, so the board's turn leaves o where it is.
    let reference = Point3::new(0.01, -0.02, 0.03);
    let rotation = UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)), 0.7);
    let world_from_board = Isometry3::from_parts(Translation3::from(-(rotation * reference.coords)), rotation);
    let scene = WindowScene { screen, occluders: Occluders::default(), reference_point_board_m: reference };
    let rasterised_sr = rasterise_window(&map, &scene, &world_from_board).solid_angle_sr(&map);
    let exact_sr = centred_rectangle_solid_angle_sr(width_m, height_m, distance_m);
    WindowSolidAngleFigure { face_texels: map.face_texels(), rasterised_sr, exact_sr, rel_error: ((rasterised_sr - exact_sr) / exact_sr).abs() }
}

/// `|Ω_rasterised − Ω_exact| / Ω_exact` at [`BENCH_FACE_TEXELS`] (bound 0.5 %).
pub fn window_solid_angle_rel_error() -> f64 {
    window_solid_angle_figure(BENCH_FACE_TEXELS).rel_error
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_figure_is_within_its_bound_and_shrinks_with_resolution() {
        let fine = window_solid_angle_figure(BENCH_FACE_TEXELS);
        assert!((fine.exact_sr - 0.8695).abs() < 5e-5, "{fine:?}");
        assert!(fine.rel_error < WINDOW_SOLID_ANGLE_REL_ERROR_BOUND, "{fine:?}");
        assert_eq!(window_solid_angle_rel_error(), fine.rel_error);
        // The raster converges: a much coarser map is off by more.
        let coarse = window_solid_angle_figure(16);
        assert!(coarse.rel_error > fine.rel_error, "{coarse:?} vs {fine:?}");
    }
}
