//! The update (Brand 2002): with `w = Uᵀc`, the residual `p = c − Uw` (projected out
//! twice, since in `f32` one pass leaves a residual along `U` of the order of the
//! rounding error times `‖c‖/‖p‖`), `ρ = ‖p‖`:
//!
//! ```text
//! [U S Vᵀ  c] = [U  p/ρ] · K · [V 0; 0 1]ᵀ,   K = [S w; 0 ρ]
//! K = Uₖ Sₖ Vₖᵀ  ⇒  U' = [U p/ρ] Uₖ,  S' = Sₖ,  V' = [V 0; 0 1] Vₖ
//! ```
//!
//! (the seed's §3.3 appends `j` to `U`; it must be `p/ρ`). Then the factorisation is
//! truncated to the working rank. Every `qr_every` updates `U = QR` and
//! `R S = Uᵣ Sᵣ Vᵣᵀ` give `U = Q Uᵣ, S = Sᵣ, V = V Vᵣ` — the same product, with `U`
//! orthonormal to working precision again. The small matrices are factorised in `f64`.

use nalgebra::{DMatrix, DVector};

use super::error::SvdError;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orthogonalisation {
    /// Gram–Schmidt twice per update and a QR every `qr_every` updates (the default).
    TwiceWithQr { qr_every: usize },
    /// One Gram–Schmidt pass and never a QR: what the seed describes, kept to show
    /// that it drifts.
    SinglePass,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineSvdConfig {
    /// `r`: the rank the factorisation answers at.
    pub rank: usize,
    /// Columns kept between updates (`2r` by default).
    pub working_rank: usize,
    pub orthogonalisation: Orthogonalisation,
    /// A residual below this fraction of the column's norm adds no new direction.
    pub new_direction_tolerance_rel: f64,
    /// Keep `V` (the images' coefficients). Off for long streams that need only `U, S`.
    pub track_v: bool,
}

impl OnlineSvdConfig {
    pub fn new(rank: usize) -> Self {
        OnlineSvdConfig {
            rank,
            working_rank: 2 * rank,
            orthogonalisation: Orthogonalisation::TwiceWithQr { qr_every: 64 },
            new_direction_tolerance_rel: 1e-6,
            track_v: true,
        }
    }
}

#[derive(Debug, Clone)]
pub struct OnlineSvd {
    pub(super) config: OnlineSvdConfig,
    rows: usize,
    /// rows × k, orthonormal columns.
    pub(super) u: DMatrix<f32>,
    /// k singular values, descending.
    pub(super) s: Vec<f32>,
    /// columns × k (when tracked); row i belongs to `column_ids[i]`.
    v: DMatrix<f32>,
    pub(super) column_ids: Vec<usize>,
    updates_since_qr: usize,
    updates: usize,
    /// Columns with missing entries that arrived before the basis could fill them.
    pub(super) pending: Vec<super::impute::PendingColumn>,
    /// The images as they arrived, for the re-imputation at `finish` (`None` once the
    /// patch has too few rows per image for it, or when `V` is not tracked).
    pub(super) kept: Option<Vec<super::refine::KeptColumn>>,
}

impl OnlineSvd {
    pub fn new(rows: usize, config: OnlineSvdConfig) -> Result<Self, SvdError> {
        if config.rank == 0 || config.working_rank < config.rank {
            return Err(SvdError::Rank { rank: config.rank, working_rank: config.working_rank });
        }
        Ok(OnlineSvd {
            config,
            rows,
            u: DMatrix::zeros(rows, 0),
            s: Vec::new(),
            v: DMatrix::zeros(0, 0),
            column_ids: Vec::new(),
            updates_since_qr: 0,
            updates: 0,
            pending: Vec::new(),
            kept: config.track_v.then(Vec::new),
        })
    }

    pub fn rows(&self) -> usize {
        self.rows
    }
    /// The current number of kept directions (≤ the working rank).
    pub fn kept_rank(&self) -> usize {
        self.s.len()
    }
    pub fn singular_values(&self) -> &[f32] {
        &self.s
    }
    pub fn updates(&self) -> usize {
        self.updates
    }
    pub fn u(&self) -> &DMatrix<f32> {
        &self.u
    }

    /// `‖UᵀU − I‖_F`, in `f64` from the stored `f32` values.
    pub fn orthogonality_error(&self) -> f64 {
        let u = self.u.map(|x| x as f64);
        let g = u.tr_mul(&u);
        (g - DMatrix::identity(self.s.len(), self.s.len())).norm()
    }

    pub(super) fn check_column(&self, column: &[f32]) -> Result<(), SvdError> {
        if column.len() != self.rows {
            return Err(SvdError::ColumnLength { expected: self.rows, found: column.len() });
        }
        if let Some((row, value)) = column.iter().copied().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SvdError::NotFinite { row, value });
        }
        Ok(())
    }

    /// Add a complete column with the caller's id.
    pub fn update(&mut self, id: usize, column: &[f32]) -> Result<(), SvdError> {
        self.check_column(column)?;
        let c = DVector::from_column_slice(column);
        let k = self.s.len();
        let (w, p) = self.project(&c);
        let rho = p.norm() as f64;
        let c_norm = c.norm() as f64;
        let new_direction = rho > self.config.new_direction_tolerance_rel * c_norm.max(f64::MIN_POSITIVE);

        // K = [S w; 0 ρ] in f64.
        let mut kmat = DMatrix::<f64>::zeros(k + 1, k + 1);
        for i in 0..k {
            kmat[(i, i)] = self.s[i] as f64;
            kmat[(i, k)] = w[i] as f64;
        }
        kmat[(k, k)] = if new_direction { rho } else { 0.0 };
        let svd = kmat.svd(true, true);
        let (uk, vt) = match (svd.u, svd.v_t) {
            (Some(u), Some(v)) => (u, v),
            _ => unreachable!("svd was asked for both factors"),
        };
        let mut order: Vec<usize> = (0..k + 1).collect();
        order.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
        // A factorisation has no more directions than rows: a patch with fewer samples
        // than the working rank stops at its row count (its QR would have no more).
        let keep = order.len().min(self.config.working_rank).min(self.rows);
        let order = &order[..keep];

        // U' = [U p/ρ] Uₖ (kept columns), accumulated in f64 per entry.
        let p_hat: Vec<f64> = if new_direction { p.iter().map(|x| *x as f64 / rho).collect() } else { vec![0.0; self.rows] };
        let mut u_new = DMatrix::<f32>::zeros(self.rows, keep);
        for (j, &col) in order.iter().enumerate() {
            for r in 0..self.rows {
                let mut acc = p_hat[r] * uk[(k, col)];
                for i in 0..k {
                    acc += self.u[(r, i)] as f64 * uk[(i, col)];
                }
                u_new[(r, j)] = acc as f32;
            }
        }
        let s_new: Vec<f32> = order.iter().map(|&col| svd.singular_values[col] as f32).collect();

        if self.config.track_v {
            // V' = [V 0; 0 1] Vₖ; Vₖ = vtᵀ.
            let n = self.column_ids.len();
            let mut v_new = DMatrix::<f32>::zeros(n + 1, keep);
            for (j, &col) in order.iter().enumerate() {
                for r in 0..n {
                    let mut acc = 0.0f64;
                    for i in 0..k {
                        acc += self.v[(r, i)] as f64 * vt[(col, i)];
                    }
                    v_new[(r, j)] = acc as f32;
                }
                v_new[(n, j)] = vt[(col, k)] as f32;
            }
            self.v = v_new;
        }
        self.column_ids.push(id);
        self.u = u_new;
        self.s = s_new;
        self.updates += 1;
        self.updates_since_qr += 1;
        if let Orthogonalisation::TwiceWithQr { qr_every } = self.config.orthogonalisation {
            if qr_every > 0 && self.updates_since_qr >= qr_every {
                self.reorthonormalise();
            }
        }
        Ok(())
    }

    /// `w = Uᵀc` and `p = c − Uw`, projected once or twice.
    fn project(&self, c: &DVector<f32>) -> (DVector<f32>, DVector<f32>) {
        if self.s.is_empty() {
            return (DVector::zeros(0), c.clone());
        }
        let mut w = self.u.tr_mul(c);
        let mut p = c - &self.u * &w;
        if !matches!(self.config.orthogonalisation, Orthogonalisation::SinglePass) {
            let w2 = self.u.tr_mul(&p);
            p -= &self.u * &w2;
            w += w2;
        }
        (w, p)
    }

    /// `U = QR`, `R S = Uᵣ Sᵣ Vᵣᵀ`: `U = Q Uᵣ`, `S = Sᵣ`, `V = V Vᵣ`.
    pub fn reorthonormalise(&mut self) {
        self.updates_since_qr = 0;
        let k = self.s.len();
        if k == 0 {
            return;
        }
        let u = self.u.map(|x| x as f64);
        let qr = u.qr();
        let (q, r) = (qr.q(), qr.r());
        let rs = DMatrix::from_fn(k, k, |i, j| r[(i, j)] * self.s[j] as f64);
        let svd = rs.svd(true, true);
        let (ur, vrt) = match (svd.u, svd.v_t) {
            (Some(u), Some(v)) => (u, v),
            _ => unreachable!("svd was asked for both factors"),
        };
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
        let qu = &q * &ur;
        self.u = DMatrix::from_fn(self.rows, k, |r, j| qu[(r, order[j])] as f32);
        self.s = order.iter().map(|&j| svd.singular_values[j] as f32).collect();
        if self.config.track_v {
            let v = self.v.map(|x| x as f64);
            let vv = v * vrt.transpose();
            self.v = DMatrix::from_fn(vv.nrows(), k, |r, j| vv[(r, order[j])] as f32);
        }
    }

    /// Forget every column (the re-imputation adds them again).
    pub(super) fn reset_factorisation(&mut self) {
        self.u = DMatrix::zeros(self.rows, 0);
        self.s.clear();
        self.v = DMatrix::zeros(0, 0);
        self.column_ids.clear();
        self.updates_since_qr = 0;
    }

    /// The column in row `row` of `V` at the whole working rank.
    pub(super) fn reconstruct_working_row(&self, row: usize) -> Vec<f64> {
        let mut out = vec![0.0f64; self.rows];
        for j in 0..self.s.len() {
            let coef = self.s[j] as f64 * self.v[(row, j)] as f64;
            for (i, o) in out.iter_mut().enumerate() {
                *o += self.u[(i, j)] as f64 * coef;
            }
        }
        out
    }

    /// Column `id` as the factorisation at rank `r` gives it back: `U_r S_r V_r[id]ᵀ`.
    pub fn reconstruct(&self, id: usize) -> Result<Vec<f32>, SvdError> {
        let row = self.column_ids.iter().position(|c| *c == id).ok_or(SvdError::UnknownColumn(id))?;
        if !self.config.track_v {
            return Err(SvdError::UnknownColumn(id));
        }
        let r = self.config.rank.min(self.s.len());
        let mut out = vec![0.0f32; self.rows];
        for j in 0..r {
            let coef = self.s[j] as f64 * self.v[(row, j)] as f64;
            for (o, i) in out.iter_mut().zip(0..self.rows) {
                *o += (self.u[(i, j)] as f64 * coef) as f32;
            }
        }
        Ok(out)
    }

    /// Column `id`'s coordinates at rank `r` in the basis `U_r`: `S_r V_r[id]ᵀ` (what a
    /// view map interpolates between images; `U_r` times them is the column).
    pub fn coefficients(&self, id: usize) -> Result<Vec<f64>, SvdError> {
        let row = self.column_ids.iter().position(|c| *c == id).ok_or(SvdError::UnknownColumn(id))?;
        if !self.config.track_v {
            return Err(SvdError::UnknownColumn(id));
        }
        let r = self.config.rank.min(self.s.len());
        Ok((0..r).map(|j| self.s[j] as f64 * self.v[(row, j)] as f64).collect())
    }

    /// Coefficients of a column in the rank-`r` basis, `x = U_rᵀ c` (for a new view).
    pub fn project_rank_r(&self, column: &[f32]) -> Result<Vec<f32>, SvdError> {
        self.check_column(column)?;
        let r = self.config.rank.min(self.s.len());
        Ok((0..r).map(|j| (0..self.rows).map(|i| self.u[(i, j)] as f64 * column[i] as f64).sum::<f64>() as f32).collect())
    }
}
