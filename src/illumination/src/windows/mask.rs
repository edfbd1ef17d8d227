//! From the directions a camera position must light to the projector pixels it shows:
//! pixel `p` is lit when `ω_B(p) = R_tᵀ normalise(s(p) − o_t)` falls in a texel of its
//! set, masked otherwise (and where `s(p)` is unknown: the pixel misses the screen).

use super::cube_map::{CubeMap, DirectionSet};
use super::screen_points::ScreenPoints;
use nalgebra::{Isometry3, Point3};

/// One flag per projector pixel (bit-packed: a plan holds one per camera position and
/// view), row by row from the top-left.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProjectorMask {
    width_px: u32,
    height_px: u32,
    bits: Vec<u64>,
}

impl ProjectorMask {
    pub fn width_px(&self) -> u32 {
        self.width_px
    }
    pub fn height_px(&self) -> u32 {
        self.height_px
    }
    /// Outside the image: masked.
    pub fn is_lit(&self, x_px: u32, y_px: u32) -> bool {
        x_px < self.width_px && y_px < self.height_px && self.bit((y_px as usize) * self.width_px as usize + x_px as usize)
    }
    pub fn lit_count(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }
    /// One flag per pixel, row-major.
    pub fn to_flags(&self) -> Vec<bool> {
        (0..self.width_px as usize * self.height_px as usize).map(|i| self.bit(i)).collect()
    }
    fn bit(&self, i: usize) -> bool {
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }
}

/// The mask that lights `directions` at pose `world_from_board` (module doc).
pub fn projector_mask(
    map: &CubeMap,
    directions: &DirectionSet,
    screen: &dyn ScreenPoints,
    world_from_board: &Isometry3<f64>,
    reference_point_board_m: &Point3<f64>,
) -> ProjectorMask {
    let (width_px, height_px) = screen.size_px();
    let o_t = world_from_board * reference_point_board_m;
    let board_from_world = world_from_board.rotation.inverse();
    let mut bits = vec![0u64; (width_px as usize * height_px as usize).div_ceil(64)];
    for y in 0..height_px {
        for x in 0..width_px {
            if screen.screen_point_m(x, y).is_some_and(|s| directions.contains(map, &(board_from_world * (s - o_t)))) {
                let i = y as usize * width_px as usize + x as usize;
                bits[i / 64] |= 1 << (i % 64);
            }
        }
    }
    ProjectorMask { width_px, height_px, bits }
}
