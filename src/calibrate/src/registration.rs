//! The object's mesh registered to the board frame `B`, two ways:
//!
//! - [`register_marked_points`]: points marked on the mesh and the same points measured
//!   in `B` (a touch probe, or triangulated from two camera views): the rigid transform
//!   that best maps one onto the other in least squares (Kabsch/Umeyama without scale,
//!   the SVD of the cross-covariance with the reflection fixed).
//! - [`register_scan`]: a scan of the object on the board (points in `B`, no
//!   correspondences) aligned to the mesh by point-to-plane ICP from a starting guess
//!   (the marked points' result, or the nominal placement), outliers past a distance
//!   gate dropped each round.
//!
//! Both give `board_from_mesh` and its RMS residual, which goes into the scene's
//! `MeshRegistration` with the mesh's content hash.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Matrix6, Point3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use vilcap_scene::calibration::{MeshRegistration, Pose, REGISTRATION_FORMAT_VERSION};

use crate::error::CalibrateError;

/// Marked points a rigid transform needs (three not on one line).
pub const MIN_MARKED_POINTS: usize = 3;

#[derive(Debug, Clone, PartialEq)]
pub struct RegistrationFit {
    pub registration: MeshRegistration,
    /// Per point used, its residual, metres.
    pub residuals_m: Vec<f64>,
    /// ICP rounds (0 for marked points).
    pub rounds: usize,
    /// Scan points inside the final distance gate.
    pub inliers: usize,
}

fn registration(board_from_mesh: &Isometry3<f64>, residuals_m: &[f64], mesh_sha256: Option<String>) -> MeshRegistration {
    let rms = (residuals_m.iter().map(|r| r * r).sum::<f64>() / residuals_m.len().max(1) as f64).sqrt();
    MeshRegistration { format_version: REGISTRATION_FORMAT_VERSION, board_from_mesh: Pose::from_isometry(board_from_mesh), rms_error_m: rms, mesh_sha256 }
}

/// The rigid `b ≈ T a` in least squares over pairs.
fn kabsch(a: &[Point3<f64>], b: &[Point3<f64>]) -> Result<Isometry3<f64>, CalibrateError> {
    let n = a.len() as f64;
    let ca = a.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let cb = b.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (p, q) in a.iter().zip(b) {
        h += (p.coords - ca) * (q.coords - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u.ok_or_else(|| degenerate("no SVD"))?, svd.v_t.ok_or_else(|| degenerate("no SVD"))?);
    let mut s = svd.singular_values;
    // Points on a line leave the rotation about it free.
    let mut sorted = [s[0], s[1], s[2]];
    sorted.sort_by(|x, y| y.total_cmp(x));
    if !(sorted[1] > 1e-9 * sorted[0].max(f64::MIN_POSITIVE)) {
        return Err(degenerate("the marked points lie on a line (or one point): the rotation about it is free"));
    }
    let d = (v_t.transpose() * u.transpose()).determinant().signum();
    s = Vector3::new(1.0, 1.0, d);
    let r = v_t.transpose() * Matrix3::from_diagonal(&s) * u.transpose();
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let t = cb - rotation * ca;
    Ok(Isometry3::from_parts(Translation3::from(t), rotation))
}

fn degenerate(reason: &str) -> CalibrateError {
    CalibrateError::DegenerateGeometry { reason: reason.into() }
}

fn check_points(what: &str, points: &[Point3<f64>]) -> Result<(), CalibrateError> {
    match points.iter().position(|p| !p.coords.iter().all(|v| v.is_finite())) {
        Some(i) => Err(CalibrateError::invalid(what, format!("point {i} is not finite"))),
        None => Ok(()),
    }
}

/// `board_from_mesh` from marked points: `mesh_points[i]` (mesh frame) is `board_points[i]` (B).
pub fn register_marked_points(mesh_points: &[Point3<f64>], board_points: &[Point3<f64>], mesh_sha256: Option<String>) -> Result<RegistrationFit, CalibrateError> {
    if mesh_points.len() != board_points.len() {
        return Err(CalibrateError::invalid("marked points", format!("{} on the mesh but {} measured", mesh_points.len(), board_points.len())));
    }
    if mesh_points.len() < MIN_MARKED_POINTS {
        return Err(CalibrateError::TooFewSamples { input: "marked points".into(), found: mesh_points.len(), need: MIN_MARKED_POINTS });
    }
    check_points("mesh points", mesh_points)?;
    check_points("board points", board_points)?;
    let t = kabsch(mesh_points, board_points)?;
    let residuals_m: Vec<f64> = mesh_points.iter().zip(board_points).map(|(a, b)| (t * a - b).norm()).collect();
    Ok(RegistrationFit { registration: registration(&t, &residuals_m, mesh_sha256), residuals_m, rounds: 0, inliers: mesh_points.len() })
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanConfig {
    /// Scan points farther than this from the mesh (after the round's transform) are
    /// not used: the board, the table, stray points.
    pub gate_m: f64,
    pub max_rounds: usize,
    /// Stop when a round moves the mesh by less than this.
    pub converged_m: f64,
}

impl Default for ScanConfig {
    fn default() -> Self {
        ScanConfig { gate_m: 0.003, max_rounds: 60, converged_m: 1e-7 }
    }
}

/// A repeating step below this (metres, plus a tenth of the turn in radians) ends ICP.
const STALL_M: f64 = 2e-5;
/// Poses kept to find a cycle: nearest-vertex matching can also settle into a loop of a
/// few poses (sets of matches taking turns), which no single step's size shows.
const CYCLE_HISTORY: usize = 8;
const CYCLE_RETURN_M: f64 = 1e-9;
const CYCLE_STEP_MAX_M: f64 = 1e-3;

/// The mesh's vertices and normals, hashed into cells for nearest-vertex queries.
struct VertexGrid {
    cell_m: f64,
    cells: HashMap<[i64; 3], Vec<usize>>,
}

impl VertexGrid {
    fn new(points: &[Point3<f64>], cell_m: f64) -> VertexGrid {
        let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for (i, p) in points.iter().enumerate() {
            cells.entry(Self::key(p, cell_m)).or_default().push(i);
        }
        VertexGrid { cell_m, cells }
    }
    fn key(p: &Point3<f64>, cell_m: f64) -> [i64; 3] {
        [0, 1, 2].map(|k| (p[k] / cell_m).floor() as i64)
    }
    /// The nearest vertex within one cell's reach.
    fn nearest(&self, points: &[Point3<f64>], q: &Point3<f64>) -> Option<(usize, f64)> {
        let k = Self::key(q, self.cell_m);
        let mut best: Option<(usize, f64)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &i in self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]).into_iter().flatten() {
                        let d = (points[i] - q).norm();
                        if best.is_none_or(|(_, b)| d < b) {
                            best = Some((i, d));
                        }
                    }
                }
            }
        }
        best
    }
}

/// `board_from_mesh` from a scan in B of the object (and whatever is near it), starting
/// from `start`. The mesh's vertices and unit normals stand for its surface (point to
/// plane: each scan point's distance along the nearest vertex's normal).
pub fn register_scan(
    mesh_vertices: &[Point3<f64>],
    mesh_normals: &[Vector3<f64>],
    scan_board: &[Point3<f64>],
    start: &Isometry3<f64>,
    config: &ScanConfig,
    mesh_sha256: Option<String>,
) -> Result<RegistrationFit, CalibrateError> {
    if mesh_vertices.len() != mesh_normals.len() || mesh_vertices.len() < MIN_MARKED_POINTS {
        return Err(CalibrateError::invalid("mesh", format!("{} vertices and {} normals", mesh_vertices.len(), mesh_normals.len())));
    }
    check_points("mesh vertices", mesh_vertices)?;
    check_points("scan points", scan_board)?;
    if !(config.gate_m > 0.0 && config.gate_m.is_finite()) {
        return Err(CalibrateError::invalid("gate_m", format!("{}: a positive distance", config.gate_m)));
    }
    // Work in the mesh frame: the scan moved by mesh_from_board, so the grid is built once.
    let grid = VertexGrid::new(mesh_vertices, config.gate_m);
    let mut board_from_mesh = *start;
    let mut previous_moved = f64::INFINITY;
    let mut history: std::collections::VecDeque<Isometry3<f64>> = std::collections::VecDeque::with_capacity(CYCLE_HISTORY);
    for round in 1..=config.max_rounds {
        let mesh_from_board = board_from_mesh.inverse();
        // Point to plane, linearised about the current transform: a small turn ω and
        // shift t of the scan in the mesh frame, minimising Σ (n · (ω × q + t + q − p))².
        let (mut a, mut b) = (Matrix6::<f64>::zeros(), Vector6::<f64>::zeros());
        let mut used = 0;
        for s in scan_board {
            let q = mesh_from_board * s;
            let Some((i, d)) = grid.nearest(mesh_vertices, &q) else { continue };
            if d > config.gate_m {
                continue;
            }
            let n = mesh_normals[i];
            let row = Vector6::new(q.y * n.z - q.z * n.y, q.z * n.x - q.x * n.z, q.x * n.y - q.y * n.x, n.x, n.y, n.z);
            let r = n.dot(&(q - mesh_vertices[i]));
            a += row * row.transpose();
            b -= row * r;
            used += 1;
        }
        if used < 6 {
            return Err(degenerate(&format!("round {round}: only {used} scan points within {} m of the mesh; start nearer or widen the gate", config.gate_m)));
        }
        let x = a.cholesky().ok_or_else(|| degenerate("the scan points do not pin the mesh (a plane or a sphere turns freely)"))?.solve(&b);
        let step = Isometry3::from_parts(Translation3::new(x[3], x[4], x[5]), UnitQuaternion::from_scaled_axis(Vector3::new(x[0], x[1], x[2])));
        // The scan moves by `step` in the mesh frame: mesh_from_board ← step · mesh_from_board.
        board_from_mesh = (step * mesh_from_board).inverse();
        let moved = Vector3::new(x[3], x[4], x[5]).norm() + Vector3::new(x[0], x[1], x[2]).norm() * 0.1;
        // Nearest-vertex matching can settle into a step that repeats itself without
        // shrinking (a vertex's neighbours trade places): a stall of micrometres is done.
        let stalled = (moved - previous_moved).abs() <= 1e-6 * previous_moved && moved < STALL_M;
        previous_moved = moved;
        // Back at a pose of two or more rounds ago (to a nanometre), with steps under a
        // millimetre: a loop of matchings, repeating for ever; as settled as ICP gets.
        let distance = |a: &Isometry3<f64>, b: &Isometry3<f64>| {
            let d = a.inverse() * b;
            d.translation.vector.norm() + d.rotation.angle() * 0.1
        };
        let cycled = moved < CYCLE_STEP_MAX_M && history.iter().rev().skip(1).any(|p| distance(p, &board_from_mesh) < CYCLE_RETURN_M);
        if history.len() == CYCLE_HISTORY {
            history.pop_front();
        }
        history.push_back(board_from_mesh);
        if moved < config.converged_m || stalled || cycled {
            let mesh_from_board = board_from_mesh.inverse();
            let residuals_m: Vec<f64> = scan_board
                .iter()
                .filter_map(|s| {
                    let q = mesh_from_board * s;
                    grid.nearest(mesh_vertices, &q).filter(|(_, d)| *d <= config.gate_m).map(|(i, _)| mesh_normals[i].dot(&(q - mesh_vertices[i])).abs())
                })
                .collect();
            let inliers = residuals_m.len();
            return Ok(RegistrationFit { registration: registration(&board_from_mesh, &residuals_m, mesh_sha256), residuals_m, rounds: round, inliers });
        }
    }
    Err(CalibrateError::NotConverged { quantity: "scan registration", iterations: config.max_rounds, reason: "ICP still moving".into() })
}
