//! The smooth dense map: block centres (projector px) → their screen points in the
//! plane's own coordinates (metres), fitted as a homography — exact for a pinhole
//! projector on a plane — optionally plus a quadratic correction in projector
//! coordinates (for a projector lens with some distortion or a slightly bent screen; on
//! an exact plane it only fits the noise, so it is a choice, not the default).

use crate::error::CalibrateError;
use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3};

/// The smooth model of projector px → plane metres.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DenseModel {
    Homography,
    /// Homography, then per axis a correction `a + b x + c y + d x² + e xy + f y²` in
    /// normalised projector coordinates, fitted to the homography's residuals.
    HomographyQuadratic,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DenseFit {
    pub h: Matrix3<f64>,
    /// Correction coefficients per axis (zero for `Homography`), over (x, y) normalised
    /// by `scale` about `centre`.
    pub correction: [[f64; 6]; 2],
    pub centre: Vector2<f64>,
    pub scale: f64,
}

impl DenseFit {
    pub(crate) fn map(&self, p: &Vector2<f64>) -> Option<Vector2<f64>> {
        let v = self.h * Vector3::new(p.x, p.y, 1.0);
        if !(v.z.abs() > 1e-15) {
            return None;
        }
        let q = (p - self.centre) / self.scale;
        let basis = [1.0, q.x, q.y, q.x * q.x, q.x * q.y, q.y * q.y];
        let corr = |k: usize| basis.iter().zip(&self.correction[k]).map(|(a, b)| a * b).sum::<f64>();
        Some(Vector2::new(v.x / v.z + corr(0), v.y / v.z + corr(1)))
    }
}

fn normaliser(points: &[Vector2<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let c = points.iter().sum::<Vector2<f64>>() / n;
    let spread = points.iter().map(|p| (p - c).norm()).sum::<f64>() / n;
    let s = if spread > 0.0 { std::f64::consts::SQRT_2 / spread } else { 1.0 };
    Matrix3::new(s, 0.0, -s * c.x, 0.0, s, -s * c.y, 0.0, 0.0, 1.0)
}

/// Normalised DLT, then Gauss–Newton on the destination residuals.
fn homography(src: &[Vector2<f64>], dst: &[Vector2<f64>]) -> Result<Matrix3<f64>, CalibrateError> {
    let degenerate = || CalibrateError::DegenerateGeometry { reason: "the block centres do not determine a homography (too few, or on a line)".into() };
    let (ts, td) = (normaliser(src), normaliser(dst));
    let mut a = DMatrix::<f64>::zeros(2 * src.len(), 9);
    for (i, (s, d)) in src.iter().zip(dst).enumerate() {
        let s = ts * Vector3::new(s.x, s.y, 1.0);
        let d = td * Vector3::new(d.x, d.y, 1.0);
        let (x, y, u, v) = (s.x, s.y, d.x, d.y);
        a.row_mut(2 * i).copy_from_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u]);
        a.row_mut(2 * i + 1).copy_from_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v]);
    }
    let svd = (a.transpose() * &a).symmetric_eigen();
    let (k, _) = svd.eigenvalues.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).ok_or_else(degenerate)?;
    let ev = svd.eigenvalues.as_slice();
    let mut sorted = ev.to_vec();
    sorted.sort_by(f64::total_cmp);
    if !(sorted[1] > 1e-12 * sorted[8]) {
        return Err(degenerate());
    }
    let h = svd.eigenvectors.column(k);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let mut hm = td.try_inverse().ok_or_else(degenerate)? * hn * ts;
    hm /= hm[(2, 2)];
    // Gauss–Newton on the 8 free entries (h33 = 1), residuals in destination units.
    for _ in 0..10 {
        let mut jtj = nalgebra::SMatrix::<f64, 8, 8>::zeros();
        let mut jtr = nalgebra::SVector::<f64, 8>::zeros();
        for (s, d) in src.iter().zip(dst) {
            let v = hm * Vector3::new(s.x, s.y, 1.0);
            let (u, w) = (Vector2::new(v.x / v.z, v.y / v.z), v.z);
            let r = u - d;
            let (x, y) = (s.x, s.y);
            let jx = nalgebra::SVector::<f64, 8>::from_row_slice(&[x / w, y / w, 1.0 / w, 0.0, 0.0, 0.0, -u.x * x / w, -u.x * y / w]);
            let jy = nalgebra::SVector::<f64, 8>::from_row_slice(&[0.0, 0.0, 0.0, x / w, y / w, 1.0 / w, -u.y * x / w, -u.y * y / w]);
            jtj += jx * jx.transpose() + jy * jy.transpose();
            jtr += jx * r.x + jy * r.y;
        }
        let Some(dp) = jtj.lu().solve(&(-jtr)) else { break };
        for k in 0..8 {
            hm[(k / 3, k % 3)] += dp[k];
        }
        if dp.norm() < 1e-14 * hm.norm() {
            break;
        }
    }
    if !hm.iter().all(|v| v.is_finite()) || !(hm.determinant().abs() > 0.0) {
        return Err(degenerate());
    }
    Ok(hm)
}

pub(crate) fn fit_dense(src: &[Vector2<f64>], dst: &[Vector2<f64>], model: DenseModel) -> Result<DenseFit, CalibrateError> {
    let need = match model {
        DenseModel::Homography => 6,
        DenseModel::HomographyQuadratic => 16,
    };
    if src.len() < need {
        return Err(CalibrateError::TooFewSamples { input: "unmasked blocks".into(), found: src.len(), need });
    }
    let h = homography(src, dst)?;
    let n = src.len() as f64;
    let centre = src.iter().sum::<Vector2<f64>>() / n;
    let scale = (src.iter().map(|p| (p - centre).norm_squared()).sum::<f64>() / n).sqrt().max(1.0);
    let mut fit = DenseFit { h, correction: [[0.0; 6]; 2], centre, scale };
    if model == DenseModel::HomographyQuadratic {
        let mut a = DMatrix::<f64>::zeros(src.len(), 6);
        let mut b = [DVector::<f64>::zeros(src.len()), DVector::<f64>::zeros(src.len())];
        for (i, (s, d)) in src.iter().zip(dst).enumerate() {
            let q = (s - centre) / scale;
            a.row_mut(i).copy_from_slice(&[1.0, q.x, q.y, q.x * q.x, q.x * q.y, q.y * q.y]);
            let m = fit.map(s).ok_or_else(|| CalibrateError::DegenerateGeometry { reason: "a block centre maps to infinity".into() })?;
            b[0][i] = d.x - m.x;
            b[1][i] = d.y - m.y;
        }
        let svd = a.svd(true, true);
        for (k, rhs) in b.iter().enumerate() {
            let c = svd.solve(rhs, 1e-12).map_err(|e| CalibrateError::DegenerateGeometry { reason: format!("quadratic correction: {e}") })?;
            fit.correction[k] = [c[0], c[1], c[2], c[3], c[4], c[5]];
        }
    }
    Ok(fit)
}
