//! The probe as a list of light cells in the board frame: the probe box-filtered onto a
//! `2h × h` lat-long grid, each cell with its exact solid angle and exact ∫ ω dω (the
//! estimator in mod.rs). Cells with no radiance, and cells whose centre direction the
//! mask refuses (the "restricted" reference), are left out: the mask is applied at cell
//! resolution, so its edge is quantised to one cell (state the rows with the result).

use std::f64::consts::PI;

use vilcap_scene::probe::EnvRotation;

use super::error::GroundTruthError;
use super::source::ProbeSource;
use crate::geometry::vec3::{dot, normalized};

/// ∫ ω dω (probe frame) and the solid angle of the lat-long cell u ∈ [u0, u1],
/// v ∈ [v0, v1], in closed form (φ = 2πu − π, θ = πv):
///
/// ```text
/// ∫ ω dω = ( S (sin φ1 − sin φ0),  S (cos φ0 − cos φ1),  C (φ1 − φ0) )
/// S = ∫ sin²θ dθ = (Δ − cos(θ0 + θ1) sin Δ) / 2,   C = ∫ sin θ cos θ dθ = sin(θ0 + θ1) sin Δ / 2
/// Ω = (φ1 − φ0)(cos θ0 − cos θ1) = (φ1 − φ0) · 2 sin((θ0 + θ1)/2) sin(Δ/2),   Δ = θ1 − θ0
/// ```
/// (the sum and difference forms avoid cancellation for small cells).
pub fn cell_direction_integral(u0: f64, u1: f64, v0: f64, v1: f64) -> ([f64; 3], f64) {
    let (phi0, phi1) = (2.0 * PI * u0 - PI, 2.0 * PI * u1 - PI);
    let (theta0, theta1) = (PI * v0, PI * v1);
    let (delta, sum) = (theta1 - theta0, theta0 + theta1);
    let s = 0.5 * (delta - sum.cos() * delta.sin());
    let c = 0.5 * sum.sin() * delta.sin();
    let dphi = phi1 - phi0;
    let m = [s * (phi1.sin() - phi0.sin()), s * (phi0.cos() - phi1.cos()), c * dphi];
    let omega_sr = dphi * 2.0 * (0.5 * sum).sin() * (0.5 * delta).sin();
    (m, omega_sr)
}

/// One cell of the light grid (or a sub-cell of one), board frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightCell {
    /// Average radiance over the cell.
    pub radiance: [f64; 3],
    /// The cell in probe lat-long coordinates (for splitting it).
    pub uv_bounds: [f64; 4],
    /// ∫_cell ω dω in the board frame: n·this is ∫_cell (n·ω) dω exactly.
    pub dir_integral: [f64; 3],
    /// The cell's mean direction (unit), board frame.
    pub dir: [f64; 3],
    pub solid_angle_sr: f64,
    /// sin of (a bound on) the cell's angular radius about `dir`: the whole cell is
    /// above the horizon of n when n·dir > this, below when n·dir < −this.
    pub horizon_sin: f64,
    /// That bound on the angular radius itself (≤ π).
    pub radius_rad: f64,
}

/// A run of neighbouring cells with a cone around them, so that a pixel can drop a
/// whole cluster below its horizon, skip the per-cell horizon test above it, and (for
/// a Lambertian surface with no possible occluder there) add it as one vector:
///
/// ```text
/// Σ_cells L_c (n·M_c) = n · Σ_cells L_c M_c      (M_c = ∫_c ω dω; every cell wholly above)
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightCluster {
    /// `cells[start..end]`.
    pub start: usize,
    pub end: usize,
    /// Unit axis and the angular radius (cos, sin) of a cone holding every cell.
    pub axis: [f64; 3],
    pub cos_radius: f64,
    pub sin_radius: f64,
    /// Σ L_c M_c per channel (row c is channel c's vector).
    pub radiance_dir_integral: [[f64; 3]; 3],
}

/// How finely bright parts of the probe are resolved (importance): a cell whose flux
/// (mean channel radiance × solid angle) exceeds `flux_ratio` × the average flux of a
/// base cell is split 2 × 2, again and again, down to `max_rows` rows (the probe's own
/// rows, or 8 × the base rows for a formula). A small sun thus keeps its own texels
/// while a smooth sky stays on the base grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    pub flux_ratio: f64,
    /// Levels of 2 × 2 splitting at most.
    pub max_levels: u32,
}

impl Default for Refinement {
    fn default() -> Self {
        Refinement { flux_ratio: 4.0, max_levels: 8 }
    }
}

/// The probe as light cells in the board frame.
#[derive(Debug, Clone)]
pub struct LightGrid {
    /// Rows of the base grid.
    pub rows: usize,
    pub cells: Vec<LightCell>,
    /// `SPLIT × SPLIT` sub-cells of `cells[i]` at `children[i·SPLIT² ..]`, made once
    /// (by [`LightGrid::with_children`]) so that no pixel pays the trigonometry.
    pub children: Vec<LightCell>,
    /// Every cell belongs to exactly one cluster, in order.
    pub clusters: Vec<LightCluster>,
    board_from_probe: [[f64; 3]; 3],
}

/// Sub-cells per side when a cell straddles the horizon.
pub const SPLIT: usize = 4;
/// Base cells per side of a cluster.
const CLUSTER_SIDE: usize = 4;

type Mask<'m> = Option<&'m (dyn Fn([f64; 3]) -> bool + Sync)>;

impl LightGrid {
    /// The uniform `2·rows × rows` grid (no refinement). `rows` is capped at the
    /// source's own rows (downsampling only: upsampling a texel grid adds no
    /// information and costs time).
    pub fn build(probe: &dyn ProbeSource, env: &EnvRotation, rows: usize, mask: Mask<'_>) -> Result<LightGrid, GroundTruthError> {
        Self::build_refined(probe, env, rows, None, mask)
    }

    /// The base grid with bright cells split (see [`Refinement`]); `None` = uniform.
    /// Cells with no radiance, and cells whose mean direction the mask refuses (the
    /// "restricted" reference), are left out: the mask acts at leaf-cell resolution, so a
    /// mask and its complement partition the cells exactly.
    pub fn build_refined(
        probe: &dyn ProbeSource,
        env: &EnvRotation,
        rows: usize,
        refine: Option<Refinement>,
        mask: Mask<'_>,
    ) -> Result<LightGrid, GroundTruthError> {
        let native = probe.native_rows();
        let rows = native.map_or(rows, |n| rows.min(n));
        if rows == 0 {
            return Err(GroundTruthError::InvalidOption {
                name: "light_rows",
                value: rows.to_string(),
                reason: "the light grid needs at least one row".into(),
            });
        }
        let r = env.probe_from_board().inverse();
        let m = r.matrix();
        let board_from_probe = [0, 1, 2].map(|i| [0, 1, 2].map(|j| m[(i, j)]));
        let mut grid = LightGrid { rows, cells: Vec::with_capacity(2 * rows * rows), children: Vec::new(), clusters: Vec::new(), board_from_probe };
        let cols = 2 * rows;
        let bounds = |row: usize, col: usize| {
            [col as f64 / cols as f64, (col + 1) as f64 / cols as f64, row as f64 / rows as f64, (row + 1) as f64 / rows as f64]
        };
        // Base cells first (their radiance is needed for the flux threshold).
        let mut base = Vec::with_capacity(cols * rows);
        for row in 0..rows {
            for col in 0..cols {
                let b = bounds(row, col);
                let radiance = checked(probe.cell_average(b[0], b[1], b[2], b[3]), row, col)?;
                base.push(radiance);
            }
        }
        let threshold = refine.map(|rf| {
            let total: f64 = (0..rows * cols).map(|i| flux(base[i], bounds(i / cols, i % cols))).sum();
            // A texel grid is never split past its own rows; a formula at most 8 × the base.
            let levels = rf.max_levels.min(16);
            let max_rows = native.map_or(rows << levels.min(3), |n| n.min(rows << levels));
            (rf.flux_ratio * total / (rows * cols) as f64, max_rows)
        });
        for tile_row in (0..rows).step_by(CLUSTER_SIDE) {
            for tile_col in (0..cols).step_by(CLUSTER_SIDE) {
                let start = grid.cells.len();
                for row in tile_row..(tile_row + CLUSTER_SIDE).min(rows) {
                    for col in tile_col..(tile_col + CLUSTER_SIDE).min(cols) {
                        grid.add_leaves(probe, base[row * cols + col], bounds(row, col), rows, threshold, mask)?;
                    }
                }
                if grid.cells.len() > start {
                    let cluster = grid.cluster(start, grid.cells.len());
                    grid.clusters.push(cluster);
                }
            }
        }
        Ok(grid)
    }

    /// Pushes the leaves of the cell over `b` (radiance given), splitting while bright.
    #[allow(clippy::too_many_arguments)]
    fn add_leaves(
        &mut self,
        probe: &dyn ProbeSource,
        radiance: [f64; 3],
        b: [f64; 4],
        rows_here: usize,
        threshold: Option<(f64, usize)>,
        mask: Mask<'_>,
    ) -> Result<(), GroundTruthError> {
        if radiance.iter().all(|&x| x == 0.0) {
            return Ok(());
        }
        if let Some((limit, max_rows)) = threshold {
            if rows_here < max_rows && flux(radiance, b) > limit {
                let [u0, u1, v0, v1] = b;
                let (um, vm) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
                for q in [[u0, um, v0, vm], [um, u1, v0, vm], [u0, um, vm, v1], [um, u1, vm, v1]] {
                    let l = checked(probe.cell_average(q[0], q[1], q[2], q[3]), 0, 0)?;
                    self.add_leaves(probe, l, q, 2 * rows_here, threshold, mask)?;
                }
                return Ok(());
            }
        }
        let Some(cell) = self.cell(radiance, b) else { return Ok(()) };
        if mask.is_some_and(|allowed| !allowed(cell.dir)) {
            return Ok(());
        }
        self.cells.push(cell);
        Ok(())
    }

    fn cluster(&self, start: usize, end: usize) -> LightCluster {
        let cells = &self.cells[start..end];
        let mut sum = [0.0; 3];
        let mut lm = [[0.0; 3]; 3];
        for c in cells {
            for k in 0..3 {
                sum[k] += c.dir[k];
                for (row, l) in lm.iter_mut().zip(c.radiance) {
                    row[k] += l * c.dir_integral[k];
                }
            }
        }
        let axis = normalized(sum).unwrap_or(cells[0].dir);
        let radius = cells.iter().map(|c| dot(axis, c.dir).clamp(-1.0, 1.0).acos() + c.radius_rad).fold(0.0f64, f64::max);
        let radius = radius.min(PI);
        LightCluster { start, end, axis, cos_radius: radius.cos(), sin_radius: radius.sin(), radiance_dir_integral: lm }
    }

    /// Makes the horizon sub-cells of every cell (a sub-cell with no direction, which
    /// cannot happen for a cell of positive size, is a zero-radiance placeholder so the
    /// indices stay aligned). Each sub-cell keeps its parent's radiance.
    pub fn with_children(mut self) -> LightGrid {
        let mut children = Vec::with_capacity(self.cells.len() * SPLIT * SPLIT);
        for cell in &self.cells {
            let [u0, u1, v0, v1] = cell.uv_bounds;
            for idx in 0..SPLIT * SPLIT {
                let (i, j, k) = ((idx % SPLIT) as f64, (idx / SPLIT) as f64, SPLIT as f64);
                let b = [u0 + (u1 - u0) * i / k, u0 + (u1 - u0) * (i + 1.0) / k, v0 + (v1 - v0) * j / k, v0 + (v1 - v0) * (j + 1.0) / k];
                children.push(self.cell(cell.radiance, b).unwrap_or(LightCell { radiance: [0.0; 3], ..*cell }));
            }
        }
        self.children = children;
        self
    }

    /// The sub-cells of `cells[index]`, if made.
    pub fn children_of(&self, index: usize) -> &[LightCell] {
        self.children.get(index * SPLIT * SPLIT..(index + 1) * SPLIT * SPLIT).unwrap_or(&[])
    }

    fn to_board(&self, d: [f64; 3]) -> [f64; 3] {
        self.board_from_probe.map(|row| dot(row, d))
    }

    /// The cell over `uv_bounds` = [u0, u1, v0, v1] with radiance `radiance`.
    pub fn cell(&self, radiance: [f64; 3], uv_bounds: [f64; 4]) -> Option<LightCell> {
        let [u0, u1, v0, v1] = uv_bounds;
        let (m_probe, solid_angle_sr) = cell_direction_integral(u0, u1, v0, v1);
        let dir_probe = normalized(m_probe)?;
        // The farthest point of a lat-long cell from an interior direction is a corner
        // (distance along a meridian or a parallel grows monotonically away from the
        // nearest point); 1.25 is margin for the mean direction not being the centre.
        let mut max_angle = 0.0f64;
        for (u, v) in [(u0, v0), (u1, v0), (u0, v1), (u1, v1)] {
            let corner = vilcap_scene::probe::direction_from_uv(u, v);
            max_angle = max_angle.max(dot(corner, dir_probe).clamp(-1.0, 1.0).acos());
        }
        let radius_rad = (1.25 * max_angle).min(PI);
        let horizon_sin = radius_rad.min(0.5 * PI).sin();
        Some(LightCell {
            radiance,
            uv_bounds,
            dir_integral: self.to_board(m_probe),
            dir: self.to_board(dir_probe),
            solid_angle_sr,
            horizon_sin,
            radius_rad,
        })
    }
}

/// Mean channel radiance × solid angle: the importance of a cell.
fn flux(radiance: [f64; 3], b: [f64; 4]) -> f64 {
    let (_, omega_sr) = cell_direction_integral(b[0], b[1], b[2], b[3]);
    (radiance[0] + radiance[1] + radiance[2]) / 3.0 * omega_sr
}

fn checked(radiance: [f64; 3], row: usize, col: usize) -> Result<[f64; 3], GroundTruthError> {
    if radiance.iter().all(|x| x.is_finite()) {
        Ok(radiance)
    } else {
        Err(GroundTruthError::InvalidOption {
            name: "probe",
            value: format!("{radiance:?} at cell ({row}, {col})"),
            reason: "radiance must be finite".into(),
        })
    }
}
