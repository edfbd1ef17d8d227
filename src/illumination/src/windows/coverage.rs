//! How the windows of one view light the object: at its reference point `o`, where
//! they were made disjoint, and at sampled surface points `x`, where they are not.
//!
//! Each camera position's screen shows the pixels whose direction *from o* it was
//! assigned. A surface point `x` sees screen point `s` in direction
//! `R_tᵀ normalise(s − x_t)` instead, so at `x` camera position `c` lights board
//! direction `ω` when the ray from `x_t = R_t x + c_t` along `R_t ω` meets the lit
//! screen at `s` (nothing in between, nothing between projector and `s`) and
//! `R_tᵀ normalise(s − o_t)` is in `c`'s assigned set.
//!
//! To first order that direction is `ω − (I − ωωᵀ)(x − o)/D`, with `D = |s − o_t|`: in
//! the board frame every window's content moves the same way, by `ρ/D` (ρ = |x − o|),
//! whatever its pose. So the outline of the union moves by about ρ/D, but where two
//! windows meet the strip between them is only `ρ |1/D_A − 1/D_B|` wide (the two screen
//! points' distances differ): doubly lit on one side of `o`, a gap on the other.
//! Over the upper hemisphere of `x`'s normal (texel centres with `n·ω > 0`):
//!
//! - `lit_sr`: lit by at least one window; `hole_sr`: by none (strips included);
//! - `overlap_sr`: lit by two or more — the doubly lit strips (zero at `o`);
//! - `unlit_strip_sr`: the gaps between windows: unlit, although some camera position
//!   sees lit screen there from `x`, masked because at `o` it belongs to another
//!   camera position (zero at `o`; the union's outline moving in is not counted, nor
//!   a bright source's part that no window was given);
//! - `cosine_weighted_lit_fraction`: `Σ_lit cos θ dω / Σ cos θ dω`, the share of the
//!   point's irradiance from a uniform sky that the windows deliver.
//!
//! The object's own shadowing of `x` is not modelled (no mesh here); occluders are the
//! scene's boxes.

use super::cube_map::{CubeMap, DirectionSet};
use super::error::{unit_or_err, WindowsError};
use super::window::{lit_point_along, WindowScene};
use nalgebra::{Isometry3, Point3, Vector3};

/// A surface point and its outward normal, in the board frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    pub position_board_m: Point3<f64>,
    pub normal_board: Vector3<f64>,
}

/// One camera position's part of a view: its pose and the directions it was assigned.
#[derive(Debug, Clone, Copy)]
pub struct LitShot<'a> {
    pub world_from_board: Isometry3<f64>,
    pub directions: &'a DirectionSet,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PointCoverage {
    /// Per texel: how many windows light that direction at this point (whole sphere).
    pub counts: Vec<u8>,
    pub hemisphere_sr: f64,
    pub lit_sr: f64,
    pub overlap_sr: f64,
    pub hole_sr: f64,
    pub unlit_strip_sr: f64,
    pub cosine_weighted_lit_fraction: f64,
}

/// Coverage at one point (module doc).
pub fn point_coverage(map: &CubeMap, scene: &WindowScene, shots: &[LitShot<'_>], point: &SurfacePoint) -> Result<PointCoverage, WindowsError> {
    let normal = unit_or_err(&point.normal_board, "point.normal_board")?;
    if !point.position_board_m.coords.iter().all(|c| c.is_finite()) {
        return Err(WindowsError::invalid("point.position_board_m", "must be finite"));
    }
    if let Some(i) = shots.iter().position(|s| s.directions.texel_count() != map.texel_count()) {
        return Err(WindowsError::invalid(format!("shots[{i}].directions"), "a set on another cube map"));
    }
    let mut counts = vec![0u8; map.texel_count()];
    // Assigned to some camera position at o.
    let union: Vec<bool> = (0..map.texel_count()).map(|t| shots.iter().any(|s| s.directions.contains_texel(t))).collect();
    // Seen from x on some screen, masked there because another position lights it at o.
    let mut masked_for_another = vec![false; map.texel_count()];
    for shot in shots {
        let pose = &shot.world_from_board;
        let (x_t, o_t) = (pose * point.position_board_m, pose * scene.reference_point_board_m);
        let boxes = scene.occluders.in_rig_frame(pose);
        let board_from_world = pose.rotation.inverse();
        for (texel, count) in counts.iter_mut().enumerate() {
            let Some(s) = lit_point_along(&scene.screen, &boxes, &x_t, &(pose.rotation * map.direction(texel))) else { continue };
            let Some(from_o) = map.texel_of(&(board_from_world * (s - o_t))) else { continue };
            if shot.directions.contains_texel(from_o) {
                *count = count.saturating_add(1);
            } else if union[from_o] {
                masked_for_another[texel] = true;
            }
        }
    }
    let mut c = PointCoverage {
        counts: Vec::new(),
        hemisphere_sr: 0.0,
        lit_sr: 0.0,
        overlap_sr: 0.0,
        hole_sr: 0.0,
        unlit_strip_sr: 0.0,
        cosine_weighted_lit_fraction: 0.0,
    };
    let (mut cosine_lit, mut cosine_all) = (0.0, 0.0);
    for (texel, &count) in counts.iter().enumerate() {
        let cos = normal.dot(&map.direction(texel));
        if cos <= 0.0 {
            continue;
        }
        let sr = map.solid_angle_sr(texel);
        c.hemisphere_sr += sr;
        cosine_all += cos * sr;
        match count {
            0 if masked_for_another[texel] => {
                c.hole_sr += sr;
                c.unlit_strip_sr += sr;
            }
            0 => c.hole_sr += sr,
            n => {
                c.lit_sr += sr;
                cosine_lit += cos * sr;
                if n >= 2 {
                    c.overlap_sr += sr;
                }
            }
        }
    }
    c.cosine_weighted_lit_fraction = if cosine_all > 0.0 { cosine_lit / cosine_all } else { 0.0 };
    c.counts = counts;
    Ok(c)
}

/// A view's coverage: at the reference point (over the board's upper hemisphere, +z of
/// `B`) and at each sampled surface point.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewCoverage {
    pub reference: PointCoverage,
    pub points: Vec<PointCoverage>,
}

pub fn view_coverage(map: &CubeMap, scene: &WindowScene, shots: &[LitShot<'_>], points: &[SurfacePoint]) -> Result<ViewCoverage, WindowsError> {
    let at_o = SurfacePoint { position_board_m: scene.reference_point_board_m, normal_board: Vector3::z() };
    let reference = point_coverage(map, scene, shots, &at_o)?;
    let points = points
        .iter()
        .enumerate()
        .map(|(i, p)| point_coverage(map, scene, shots, p).map_err(|e| prefix(e, i)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ViewCoverage { reference, points })
}

fn prefix(e: WindowsError, i: usize) -> WindowsError {
    match e {
        WindowsError::InvalidInput { field, reason } => WindowsError::InvalidInput { field: format!("points[{i}].{}", field.trim_start_matches("point.")), reason },
    }
}
