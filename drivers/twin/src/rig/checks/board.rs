//! `board_bounce_rel_error`: the board's bounce onto the object (board_bounce.rs) at the
//! renderer's board grid against the same path on a grid six times finer each way. The
//! object is the default one resting on a white board under the full-white screen, seen
//! from above at a tilted pose; the bounce is a render with it less one without. What
//! this measures is the cells' piecewise-constant radiance and one-ray visibility; the
//! cosine-weighted solid angle of each cell is exact (Lambert's contour formula, tested
//! against the rectangle's form factor in board_bounce.rs).

use super::pose;
use crate::rig::error::{invalid, RigError};
use crate::rig::prepared::PreparedRig;
use crate::rig::render::RigRenderOptions;
use crate::rig::world::{BoardPlane, RigWorld};
use nalgebra::{Isometry3, Translation3};

pub const BOARD_BOUNCE_BOUND_REL: f64 = 0.02;
/// The reference grid against the renderer's.
const FINER: u32 = 4;

#[derive(Debug, Clone, PartialEq)]
pub struct BoardBounceCheck {
    /// Σ |bounce − finer bounce| / Σ finer bounce over the object's pixels (green).
    pub board_bounce_rel_error: f64,
    /// The bounce's share of the object's light (mean over its pixels).
    pub board_bounce_share: f64,
    pub pixels: usize,
}

/// The default object on a white 24 × 18 cm board, its lowest point 1 mm above it.
pub fn board_world(board_bounce: bool) -> Result<RigWorld, RigError> {
    let mut world = RigWorld::bare();
    let lowest_m = world.object.as_ref().map_or(0.0, |o| o.mesh.positions_m.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min));
    world.board = Some(BoardPlane::uniform(Isometry3::from_parts(Translation3::new(0.0, 0.0, lowest_m - 0.001), Default::default()), 0.12, 0.09, 0.8));
    let mut cam = RigWorld::default_camera("board", 64, 48, 0.12, [0.0, 0.55, 0.75])?;
    cam.body = None;
    world.cameras = vec![cam];
    world.light_paths.board_bounce = board_bounce;
    world.light_paths.path_depth = if board_bounce { 2 } else { 1 };
    Ok(world)
}

pub fn board_bounce_check(options: &RigRenderOptions) -> Result<BoardBounceCheck, RigError> {
    let without = PreparedRig::new(board_world(false)?)?;
    let with = PreparedRig::new(board_world(true)?)?;
    let world_from_board = pose(-20f64.to_radians(), 10f64.to_radians(), [0.0; 3]);
    let screen = with.intended_radiance(vec![[1.0; 3]; with.footprints().pixels.len()])?;
    let fine_options = RigRenderOptions { board_cells_per_axis: options.board_cells_per_axis * FINER, ..options.clone() };
    let base = without.render(0, &world_from_board, &screen, options)?;
    let mask = base.object_mask.clone();
    let coarse = with.render(0, &world_from_board, &screen, options)?;
    let fine = with.render(0, &world_from_board, &screen, &fine_options)?;
    let (mut error, mut bounce, mut share, mut pixels) = (0.0, 0.0, 0.0, 0usize);
    for (i, on) in mask.iter().enumerate() {
        if !on {
            continue;
        }
        let (b, c, f) = (base.radiance_rel[i][1], coarse.radiance_rel[i][1], fine.radiance_rel[i][1]);
        error += (c - f).abs();
        bounce += f - b;
        if f > 0.0 {
            share += (f - b) / f;
        }
        pixels += 1;
    }
    if pixels == 0 || !(bounce > 0.0) {
        return Err(invalid("board check", format!("{pixels} object pixels, bounce {bounce}"), "nothing to compare"));
    }
    Ok(BoardBounceCheck { board_bounce_rel_error: error / bounce, board_bounce_share: share / pixels as f64, pixels })
}
