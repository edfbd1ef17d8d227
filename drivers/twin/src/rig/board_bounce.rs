//! The screen's light off the tracking board onto the object (`LightPaths::board_bounce`,
//! a path of depth 2: screen → board → object → camera).
//!
//! The board is a Lambertian rectangle (`BoardPlane`) under the object. It is cut into
//! `n_u × n_v` cells; each cell's radiance is taken as uniform, that of its centre, which
//! is shaded per frame exactly as any visible point is (the screen's light with the
//! object's shadow on the board, the room's where there is one), at the cell's mean
//! albedo (a printed board's tags are averaged over the cell): the cell centres are
//! extra shading points of the pose. A point `x` of the object receives
//!
//! ```text
//! L_o(x) += Σ_cells f_r(x, ω_c, ωo) · L_cell · Ω⁺_c(x) · V(x, c)
//! Ω⁺_c(x) = ∫_cell (n·ω)⁺ dω  = ½ Σ_edges θ_i (n · γ̂_i)      (Lambert's contour formula)
//! ```
//!
//! with the cell's polygon clipped to the half-space above `x`'s tangent plane first, so
//! the cosine-weighted solid angle is exact for any orientation and distance; `f_r` is
//! taken at the direction of the cell's centre, and `V` is one ray to it (the object,
//! boxes and the sphere block it). A cell nearer `x` than three of its diagonals is cut
//! into 4 × 4 parts for `f_r`, `Ω⁺` and `V` (its radiance stays the cell's): near the
//! object's contact with the board what the object hides of a cell changes across it. Per pose: the weights `f_r Ω⁺ V` of every
//! (point, cell) pair that sees anything; per frame: the cells' radiance, then one
//! multiply-add per pair. The error is the cells' piecewise-constant radiance and
//! visibility (`vilcap bench twin`'s `board_bounce_rel_error`, against a grid six times
//! finer). The board's own points receive nothing from it (they are in its plane).

use super::scene::{Brdf, PoseScene, ShadePoint};
use super::vecm::{add_scaled, dot, norm, point, sub, vector};
use super::world::BoardPlane;
use crate::geometry::vec3::cross;
use nalgebra::Isometry3;

/// The board's cells as extra shading points, and per camera shading point the cells
/// it sees with their weights (`f_r Ω⁺ V`, RGB).
#[derive(Debug)]
pub(crate) struct BoardBounce {
    /// Index of the first cell among the pose's shading points.
    pub first_cell: usize,
    pub cells: usize,
    /// Per shading point below `first_cell`: its entries are `offsets[k]..offsets[k+1]`.
    pub offsets: Vec<u32>,
    pub entries: Vec<(u32, [f32; 3])>,
}

/// Cells along the board's two axes for `per_axis` along its longer one.
pub(crate) fn cell_counts(board: &BoardPlane, per_axis: u32) -> (u32, u32) {
    let (w, h) = (board.half_width_m, board.half_height_m);
    let per_axis = per_axis.max(1);
    if w >= h {
        (per_axis, ((f64::from(per_axis) * h / w).round() as u32).max(1))
    } else {
        (((f64::from(per_axis) * w / h).round() as u32).max(1), per_axis)
    }
}

/// The cells' corners (world, counter-clockwise seen from the board's +z) and their
/// shading points (normal +z, seen along it: a Lambertian cell's radiance does not
/// depend on the view).
pub(crate) fn board_cells(board: &BoardPlane, world_from_board: &Isometry3<f64>, per_axis: u32) -> Vec<([[f64; 3]; 4], ShadePoint)> {
    let world_from_plane = world_from_board * board.board_from_plane;
    let (nu, nv) = cell_counts(board, per_axis);
    let (du, dv) = (2.0 * board.half_width_m / f64::from(nu), 2.0 * board.half_height_m / f64::from(nv));
    let n = vector(&world_from_plane, [0.0, 0.0, 1.0]);
    let mut out = Vec::with_capacity((nu * nv) as usize);
    for j in 0..nv {
        for i in 0..nu {
            let (u0, v0) = (-board.half_width_m + f64::from(i) * du, -board.half_height_m + f64::from(j) * dv);
            let corners = [[u0, v0], [u0 + du, v0], [u0 + du, v0 + dv], [u0, v0 + dv]].map(|[u, v]| point(&world_from_plane, [u, v, 0.0]));
            let c = point(&world_from_plane, [u0 + du / 2.0, v0 + dv / 2.0, 0.0]);
            // A cell sends its print's mean albedo times its irradiance (Lambertian).
            let albedo = board.mean_albedo(u0, v0, u0 + du, v0 + dv);
            let sp = ShadePoint { position_m: c, origin_m: add_scaled(c, n, 1e-9), normal: n, wo: n, brdf: Brdf::Lambertian([albedo; 3]) };
            out.push((corners, sp));
        }
    }
    out
}

/// `∫_polygon (n·ω)⁺ dω` at `x`: the polygon clipped to `n·(y − x) > 0`, then Lambert's
/// contour formula (exact for a planar polygon).
pub(crate) fn cosine_solid_angle_sr(x: [f64; 3], n: [f64; 3], polygon: &[[f64; 3]]) -> f64 {
    let clipped = clip_above(x, n, polygon);
    if clipped.len() < 3 {
        return 0.0;
    }
    let dirs: Vec<[f64; 3]> = clipped
        .iter()
        .map(|p| {
            let d = sub(*p, x);
            let l = norm(d);
            d.map(|c| c / l)
        })
        .collect();
    let mut sum = 0.0;
    for i in 0..dirs.len() {
        let (a, b) = (dirs[i], dirs[(i + 1) % dirs.len()]);
        let g = cross(a, b);
        let gl = norm(g);
        if gl < 1e-15 {
            continue;
        }
        let theta = dot(a, b).clamp(-1.0, 1.0).acos();
        sum += theta * dot(n, g) / gl;
    }
    // The contour's orientation decides the sign; a polygon above the plane gives one.
    (0.5 * sum).abs()
}

/// Sutherland–Hodgman against one plane: the part of `polygon` with `n·(y − x) > ε`.
fn clip_above(x: [f64; 3], n: [f64; 3], polygon: &[[f64; 3]]) -> Vec<[f64; 3]> {
    const EPS_M: f64 = 1e-9;
    let side = |p: &[f64; 3]| dot(n, sub(*p, x)) - EPS_M;
    let mut out = Vec::with_capacity(polygon.len() + 2);
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        let (sa, sb) = (side(&a), side(&b));
        if sa > 0.0 {
            out.push(a);
        }
        if (sa > 0.0) != (sb > 0.0) {
            let t = sa / (sa - sb);
            out.push([0, 1, 2].map(|k| a[k] + t * (b[k] - a[k])));
        }
    }
    out
}

/// Cells nearer than this many of their diagonals are cut into `NEAR_SPLIT²` parts for
/// visibility and the BRDF (the object's own occlusion and its contact with the board
/// vary across a near cell); farther ones are taken whole.
const NEAR_DIAGONALS: f64 = 3.0;
const NEAR_SPLIT: usize = 4;

/// `Σ_parts f_r(ω_part) Ω⁺_part V_part` of one cell at a shading point.
fn cell_weight(scene: &PoseScene, sp: &ShadePoint, quad: &[[f64; 3]; 4], board_normal: [f64; 3]) -> [f64; 3] {
    let centre = [0, 1, 2].map(|k| quad.iter().map(|q| q[k]).sum::<f64>() / 4.0);
    let diagonal = norm(sub(quad[2], quad[0]));
    let split = if norm(sub(centre, sp.position_m)) < NEAR_DIAGONALS * diagonal { NEAR_SPLIT } else { 1 };
    let (eu, ev) = (sub(quad[1], quad[0]), sub(quad[3], quad[0]));
    let at = |u: f64, v: f64| [0, 1, 2].map(|k| quad[0][k] + u * eu[k] + v * ev[k]);
    let mut sum = [0.0; 3];
    for j in 0..split {
        for i in 0..split {
            let (u0, v0, d) = (i as f64 / split as f64, j as f64 / split as f64, 1.0 / split as f64);
            let part = [at(u0, v0), at(u0 + d, v0), at(u0 + d, v0 + d), at(u0, v0 + d)];
            let omega = cosine_solid_angle_sr(sp.position_m, sp.normal, &part);
            if omega <= 0.0 {
                continue;
            }
            let to = sub(at(u0 + d / 2.0, v0 + d / 2.0), sp.origin_m);
            let dist = norm(to);
            let dir = to.map(|c| c / dist);
            // From below the board its cells face away.
            if dot(dir, board_normal) >= 0.0 || scene.blocked(sp.origin_m, dir, dist * (1.0 - 1e-9)) {
                continue;
            }
            let f = sp.brdf.eval(sp.normal, dir, sp.wo);
            for c in 0..3 {
                sum[c] += f[c] * omega;
            }
        }
    }
    sum
}

impl BoardBounce {
    /// The weights of every camera shading point (`points[..first_cell]`) toward every
    /// cell (`cells`, the points from `first_cell` on, with their corners).
    pub(crate) fn build(scene: &PoseScene, board: &BoardPlane, points: &[ShadePoint], first_cell: usize, corners: &[[[f64; 3]; 4]], threads: usize) -> BoardBounce {
        let board_normal = vector(&(scene.world_from_board * board.board_from_plane), [0.0, 0.0, 1.0]);
        let board_origin = point(&(scene.world_from_board * board.board_from_plane), [0.0; 3]);
        const CHUNK: usize = 64;
        let chunks = first_cell.div_ceil(CHUNK) as u32;
        let per_chunk = super::render::par_rows(chunks, threads, |c| {
            let range = c as usize * CHUNK..((c as usize + 1) * CHUNK).min(first_cell);
            range
                .map(|k| {
                    let sp = &points[k];
                    // The board's own points: in its plane, they see none of it.
                    if dot(sub(sp.position_m, board_origin), board_normal).abs() < 1e-7 {
                        return Vec::new();
                    }
                    let mut entries = Vec::new();
                    for (cell, quad) in corners.iter().enumerate() {
                        let w = cell_weight(scene, sp, quad, board_normal);
                        if w.iter().any(|v| *v > 0.0) {
                            entries.push((cell as u32, w.map(|v| v as f32)));
                        }
                    }
                    entries
                })
                .collect::<Vec<_>>()
        });
        let mut offsets = Vec::with_capacity(first_cell + 1);
        let mut entries = Vec::new();
        offsets.push(0);
        for point_entries in per_chunk.into_iter().flatten() {
            entries.extend(point_entries);
            offsets.push(entries.len() as u32);
        }
        BoardBounce { first_cell, cells: corners.len(), offsets, entries }
    }

    /// The bounce onto shading point `k` given the cells' radiance this frame.
    pub(crate) fn at(&self, k: usize, cell_radiance: &[[f64; 3]]) -> [f64; 3] {
        let mut sum = [0.0; 3];
        if k + 1 >= self.offsets.len() {
            return sum;
        }
        for (cell, w) in &self.entries[self.offsets[k] as usize..self.offsets[k + 1] as usize] {
            let l = cell_radiance[*cell as usize];
            for c in 0..3 {
                sum[c] += f64::from(w[c]) * l[c];
            }
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cosine_solid_angle_of_a_rectangle_is_its_form_factor_times_pi() {
        // A point 1 m below the centre of a 1.22 × 0.91 m rectangle, facing it.
        let rect = [[-0.61, -0.455, 1.0], [0.61, -0.455, 1.0], [0.61, 0.455, 1.0], [-0.61, 0.455, 1.0]];
        let (x, y) = (0.61f64, 0.455f64);
        let corner = (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan() + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan()) / 2.0;
        let want = 4.0 * corner;
        let got = cosine_solid_angle_sr([0.0; 3], [0.0, 0.0, 1.0], &rect);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        // Facing away: nothing; edge-on through its middle: half the facing-up share of
        // a half-space view is not simple, but a normal in the plane sees half of it
        // clipped, which must be less than the full view.
        assert_eq!(cosine_solid_angle_sr([0.0; 3], [0.0, 0.0, -1.0], &rect), 0.0);
        let side = cosine_solid_angle_sr([0.0; 3], [1.0, 0.0, 0.0], &rect);
        assert!(side > 0.0 && side < want, "{side}");
        // Clipping by the tangent plane: a rectangle straddling it counts its upper part.
        let upper = [[-0.61, 0.0, 1.0], [0.61, 0.0, 1.0], [0.61, 0.455, 1.0], [-0.61, 0.455, 1.0]];
        let straddling = cosine_solid_angle_sr([0.0; 3], [0.0, 1.0, 0.0], &rect);
        assert!((straddling - cosine_solid_angle_sr([0.0; 3], [0.0, 1.0, 0.0], &upper)).abs() < 1e-12);
    }

    #[test]
    fn the_cosine_solid_angles_of_a_hemisphere_cover_pi() {
        // A huge square close above a point: nearly the whole hemisphere, π sr cosine
        // weighted.
        let big = [[-1e4, -1e4, 1.0], [1e4, -1e4, 1.0], [1e4, 1e4, 1.0], [-1e4, 1e4, 1.0]];
        let got = cosine_solid_angle_sr([0.0; 3], [0.0, 0.0, 1.0], &big);
        assert!((got - std::f64::consts::PI).abs() < 1e-3, "{got}");
    }
}
