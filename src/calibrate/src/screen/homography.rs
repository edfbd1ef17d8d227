//! A plane-to-plane homography from point pairs: Hartley-normalised DLT for the start,
//! then Gauss–Newton on the destination's residuals (the noise is there: the plane
//! points come from camera rays, the projector pixels are exact), and the collinearity
//! check that refuses a fit the points cannot determine.

use crate::error::CalibrateError;
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector2, Vector3};

/// Smallest ratio of the points' spread across to along (after normalisation) that
/// still fixes a homography: below it the points are (nearly) on a line.
pub(crate) const MIN_SPREAD_RATIO: f64 = 1e-3;
const GAUSS_NEWTON_ITERATIONS: usize = 20;

/// Similarity that moves the points' centroid to 0 and their mean distance to √2.
fn normaliser(points: &[Vector2<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let mean = points.iter().map(|p| (p - c).norm()).sum::<f64>() / n;
    let s = if mean > 0.0 { std::f64::consts::SQRT_2 / mean } else { 1.0 };
    Matrix3::new(s, 0.0, -s * c.x, 0.0, s, -s * c.y, 0.0, 0.0, 1.0)
}

fn apply(h: &Matrix3<f64>, p: &Vector2<f64>) -> Option<Vector2<f64>> {
    let v = h * Vector3::new(p.x, p.y, 1.0);
    (v.z.abs() > f64::EPSILON * v.norm()).then(|| Vector2::new(v.x / v.z, v.y / v.z))
}

/// Ratio of the smaller to the larger principal spread of the points.
pub(crate) fn spread_ratio(points: &[Vector2<f64>]) -> f64 {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let cov = points.iter().fold(nalgebra::Matrix2::zeros(), |a, p| a + (p - c) * (p - c).transpose()) / n;
    let e = cov.symmetric_eigenvalues();
    let (lo, hi) = (e.min(), e.max());
    if hi > 0.0 {
        (lo.max(0.0) / hi).sqrt()
    } else {
        0.0
    }
}

/// `dst ≈ H src` in the least-squares sense on `dst`; `what` names the input in errors.
pub(crate) fn fit_homography(src: &[Vector2<f64>], dst: &[Vector2<f64>], what: &str) -> Result<Matrix3<f64>, CalibrateError> {
    if src.len() != dst.len() || src.len() < 4 {
        return Err(CalibrateError::TooFewSamples { input: what.into(), found: src.len().min(dst.len()), need: 4 });
    }
    for (name, pts) in [("projector pixels", src), ("plane points", dst)] {
        let r = spread_ratio(pts);
        if r.is_nan() || r < MIN_SPREAD_RATIO {
            return Err(CalibrateError::DegenerateGeometry { reason: format!("{what}: the {name} lie on a line (spread ratio {r:.1e}): a homography needs them spread over an area") });
        }
    }
    let (ts, td) = (normaliser(src), normaliser(dst));
    let s: Vec<Vector2<f64>> = src.iter().map(|p| (ts * Vector3::new(p.x, p.y, 1.0)).xy()).collect();
    let d: Vec<Vector2<f64>> = dst.iter().map(|p| (td * Vector3::new(p.x, p.y, 1.0)).xy()).collect();
    // DLT: each pair gives two rows of A h = 0.
    let mut a = DMatrix::<f64>::zeros(2 * s.len(), 9);
    for (k, (p, q)) in s.iter().zip(&d).enumerate() {
        let (x, y, u, v) = (p.x, p.y, q.x, q.y);
        let r0 = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u];
        let r1 = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v];
        for j in 0..9 {
            a[(2 * k, j)] = r0[j];
            a[(2 * k + 1, j)] = r1[j];
        }
    }
    let ata = a.transpose() * &a;
    let eig = ata.symmetric_eigen();
    let (imin, _) = eig.eigenvalues.iter().enumerate().min_by(|x, y| x.1.total_cmp(y.1)).ok_or_else(|| CalibrateError::invalid(what, "no points"))?;
    let h = eig.eigenvectors.column(imin);
    let mut hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    if hn[(2, 2)].abs() > 1e-9 {
        hn /= hn[(2, 2)];
        hn = gauss_newton(hn, &s, &d);
    }
    let td_inv = td.try_inverse().ok_or_else(|| CalibrateError::invalid(what, "plane points not normalisable"))?;
    let mut out = td_inv * hn * ts;
    let scale = if out[(2, 2)].abs() > 1e-300 { out[(2, 2)] } else { out.norm() };
    out /= scale;
    if !out.iter().all(|v| v.is_finite()) || out.determinant() == 0.0 {
        return Err(CalibrateError::DegenerateGeometry { reason: format!("{what}: the homography came out singular") });
    }
    Ok(out)
}

/// Minimises Σ |dst − H src|² over the eight entries (H₃₃ = 1), in normalised coordinates.
fn gauss_newton(mut h: Matrix3<f64>, src: &[Vector2<f64>], dst: &[Vector2<f64>]) -> Matrix3<f64> {
    let cost = |h: &Matrix3<f64>| src.iter().zip(dst).map(|(p, q)| apply(h, p).map_or(f64::INFINITY, |m| (m - q).norm_squared())).sum::<f64>();
    let mut current = cost(&h);
    for _ in 0..GAUSS_NEWTON_ITERATIONS {
        let mut jtj = SMatrix::<f64, 8, 8>::zeros();
        let mut jtr = SVector::<f64, 8>::zeros();
        for (p, q) in src.iter().zip(dst) {
            let v = h * Vector3::new(p.x, p.y, 1.0);
            let w = v.z;
            let (x, y) = (v.x / w, v.y / w);
            let jx = SVector::<f64, 8>::from_column_slice(&[p.x / w, p.y / w, 1.0 / w, 0.0, 0.0, 0.0, -x * p.x / w, -x * p.y / w]);
            let jy = SVector::<f64, 8>::from_column_slice(&[0.0, 0.0, 0.0, p.x / w, p.y / w, 1.0 / w, -y * p.x / w, -y * p.y / w]);
            jtj += jx * jx.transpose() + jy * jy.transpose();
            jtr += jx * (q.x - x) + jy * (q.y - y);
        }
        let Some(step) = jtj.cholesky().map(|c| c.solve(&jtr)) else { break };
        let mut next = h;
        for k in 0..8 {
            next[(k / 3, k % 3)] += step[k];
        }
        let c = cost(&next);
        if c.partial_cmp(&current) != Some(std::cmp::Ordering::Less) {
            break;
        }
        let done = current - c <= 1e-14 * current;
        (h, current) = (next, c);
        if done {
            break;
        }
    }
    h
}

/// `H p` as a point, `None` where `p` maps to infinity.
pub(crate) fn map_point(h: &Matrix3<f64>, p: &Vector2<f64>) -> Option<Vector2<f64>> {
    apply(h, p)
}
