//! Columns with missing entries (samples occluded, saturated or masked in that image).
//!
//! Once the basis has rank `r` and a column has at least `2r` known rows, its missing
//! rows are filled from the known ones through the rank-`r` basis restricted to them:
//!
//! ```text
//! x = U₊⁺ c₊        (least squares over the known rows; U₊ is not orthogonal,
//! c₋ = U₋ x          so the seed's (U₊S)⁻¹ is not its inverse)
//! ```
//!
//! and the completed column is added as any other. Columns that arrive before there is
//! a basis wait; when `bootstrap_columns` of them are waiting (or at `finish`), they
//! are completed together by a batch low-rank fill (alternating least squares on their
//! known entries), which gives the first basis. None is ever dropped.

use nalgebra::{DMatrix, DVector};

use super::error::SvdError;
use super::online::OnlineSvd;

#[derive(Debug, Clone)]
pub(crate) struct PendingColumn {
    id: usize,
    column: Vec<f32>,
    known: Vec<bool>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Incorporated {
    /// Added now (complete, or filled in).
    Now,
    /// Waiting for a basis that can fill it.
    Pending,
}

/// Singular values of the restricted basis below this fraction of the largest count as
/// zero in the pseudo-inverse.
const PINV_TOLERANCE_REL: f64 = 0.05;
/// Rounds of the bootstrap's alternating least squares (each a solve per column and
/// per row of a block of 4r columns: cheap).
const BOOTSTRAP_ROUNDS: usize = 100;

impl OnlineSvd {
    /// Add a column whose rows where `known` is false are missing (their values are
    /// ignored).
    pub fn update_masked(&mut self, id: usize, column: &[f32], known: &[bool]) -> Result<Incorporated, SvdError> {
        if known.len() != column.len() {
            return Err(SvdError::MaskLength { expected: column.len(), found: known.len() });
        }
        let sanitized: Vec<f32> = column.iter().zip(known).map(|(v, k)| if *k { *v } else { 0.0 }).collect();
        self.check_column(&sanitized)?;
        self.keep_column(id, &sanitized, known);
        if known.iter().all(|k| *k) {
            self.update(id, &sanitized)?;
            self.drain_pending()?;
            return Ok(Incorporated::Now);
        }
        match self.fill(&sanitized, known) {
            Some(filled) => {
                self.update(id, &filled)?;
                self.drain_pending()?;
                Ok(Incorporated::Now)
            }
            None => {
                self.pending.push(PendingColumn { id, column: sanitized, known: known.to_vec() });
                if self.kept_rank() < self.config.rank && self.pending.len() >= self.bootstrap_columns() && self.every_row_known_enough() {
                    self.bootstrap()?;
                }
                Ok(Incorporated::Pending)
            }
        }
    }

    /// Waiting columns that start the basis when there is none.
    fn bootstrap_columns(&self) -> usize {
        4 * self.config.rank
    }

    /// Whether every row is known in at least `2r` waiting columns: a row known fewer
    /// times has its `r` basis coefficients barely determined (with exactly `r` they
    /// interpolate its known values and extrapolate anything), and its fill would be a
    /// guess that the basis then keeps — the same `2r` the seed's correction asks of the
    /// known rows of a column.
    fn every_row_known_enough(&self) -> bool {
        let need = 3 * self.config.rank;
        (0..self.rows()).all(|i| self.pending.iter().filter(|p| p.known[i]).take(need).count() >= need)
    }

    /// The end of the stream: complete whatever still waits (by the bootstrap's fill if
    /// there is no basis yet). Returns how many columns were added.
    pub fn finish(&mut self) -> Result<usize, SvdError> {
        let before = self.pending.len();
        if before == 0 {
            self.refine_imputation()?;
            return Ok(0);
        }
        if self.kept_rank() < self.config.rank {
            self.bootstrap()?;
        }
        self.drain_pending()?;
        // Columns with too few known rows for the basis: filled from the basis' best
        // guess with every known row used (never dropped).
        let rest = std::mem::take(&mut self.pending);
        for p in rest {
            let filled = self.fill_any(&p.column, &p.known);
            self.update(p.id, &filled)?;
        }
        self.refine_imputation()?;
        Ok(before)
    }

    /// The batch fill of the waiting block, then each column added in arrival order.
    fn bootstrap(&mut self) -> Result<(), SvdError> {
        let block = std::mem::take(&mut self.pending);
        let (rows, cols) = (self.rows(), block.len());
        let mut m = DMatrix::<f64>::zeros(rows, cols);
        for i in 0..rows {
            let known: Vec<f64> = block.iter().filter(|p| p.known[i]).map(|p| p.column[i] as f64).collect();
            let mean = if known.is_empty() { 0.0 } else { known.iter().sum::<f64>() / known.len() as f64 };
            for (j, p) in block.iter().enumerate() {
                m[(i, j)] = if p.known[i] { p.column[i] as f64 } else { mean };
            }
        }
        let r = self.config.rank.min(cols).min(rows);
        // Alternating least squares on the known entries only, from the mean-filled
        // block's leading singular vectors: coefficients per column from its known
        // rows, then basis rows from the columns that know them. Unlike refilling and
        // re-factorising, each round solves exactly for one factor, so a contiguous
        // hidden block does not hold the fill near its starting guess.
        let svd = m.clone().svd(true, false);
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
        let u0 = svd.u.as_ref().map(|u| u.select_columns(&order[..r])).unwrap_or_else(|| DMatrix::zeros(rows, r));
        let mut basis = u0;
        let mut coef = DMatrix::<f64>::zeros(cols, r);
        for _ in 0..BOOTSTRAP_ROUNDS {
            for (j, p) in block.iter().enumerate() {
                let known: Vec<usize> = (0..rows).filter(|i| p.known[*i]).collect();
                let a = DMatrix::from_fn(known.len(), r, |k, c| basis[(known[k], c)]);
                let b = DVector::from_iterator(known.len(), known.iter().map(|i| m[(*i, j)]));
                if let Some(x) = least_squares(a, b) {
                    coef.set_row(j, &x.transpose());
                }
            }
            for i in 0..rows {
                let known: Vec<usize> = (0..cols).filter(|j| block[*j].known[i]).collect();
                if known.is_empty() {
                    continue;
                }
                let a = DMatrix::from_fn(known.len(), r, |k, c| coef[(known[k], c)]);
                let b = DVector::from_iterator(known.len(), known.iter().map(|j| m[(i, *j)]));
                if let Some(x) = least_squares(a, b) {
                    basis.set_row(i, &x.transpose());
                }
            }
        }
        let low = &basis * coef.transpose();
        for (j, p) in block.iter().enumerate() {
            for i in 0..rows {
                if !p.known[i] {
                    m[(i, j)] = low[(i, j)];
                }
            }
        }
        for (j, p) in block.iter().enumerate() {
            let col: Vec<f32> = (0..rows).map(|i| m[(i, j)] as f32).collect();
            self.update(p.id, &col)?;
        }
        Ok(())
    }

    /// Fill with the basis from whatever rows are known (used only at `finish`).
    fn fill_any(&self, column: &[f32], known: &[bool]) -> Vec<f32> {
        let known_rows: Vec<usize> = (0..column.len()).filter(|i| known[*i]).collect();
        // Fewer known rows than 2r leave r coefficients barely determined, and their
        // min-norm solution can be huge (one vertex's RGB against a rank-4 basis): use
        // only the leading directions two known rows each can pin down.
        let r = self.config.rank.min(self.kept_rank()).min((known_rows.len() / 2).max(1));
        if r == 0 || known_rows.is_empty() {
            return column.to_vec();
        }
        let u_known = DMatrix::<f64>::from_fn(known_rows.len(), r, |i, j| self.u[(known_rows[i], j)] as f64);
        let c_known = DVector::<f64>::from_iterator(known_rows.len(), known_rows.iter().map(|i| column[*i] as f64));
        let svd = u_known.svd(true, true);
        let largest = svd.singular_values.max();
        let Ok(x) = svd.solve(&c_known, PINV_TOLERANCE_REL * largest.max(f64::MIN_POSITIVE)) else { return column.to_vec() };
        let mut out = column.to_vec();
        for (i, o) in out.iter_mut().enumerate() {
            if !known[i] {
                *o = (0..r).map(|j| self.u[(i, j)] as f64 * x[j]).sum::<f64>() as f32;
            }
        }
        out
    }

    /// Columns still waiting for a basis that can fill them.
    pub fn pending_count(&self) -> usize {
        self.pending.len()
    }

    fn drain_pending(&mut self) -> Result<(), SvdError> {
        loop {
            let ready = self.pending.iter().position(|p| self.fill(&p.column, &p.known).is_some());
            let Some(i) = ready else { return Ok(()) };
            let p = self.pending.remove(i);
            let filled = self.fill(&p.column, &p.known).unwrap_or(p.column);
            self.update(p.id, &filled)?;
        }
    }

    /// The column with its missing rows filled, if the basis can do it.
    fn fill(&self, column: &[f32], known: &[bool]) -> Option<Vec<f32>> {
        // The whole working basis (up to 2r directions), not only the leading r: with
        // hundreds of known rows the extra directions are well determined, and they
        // carry what the leading r leave out of the hidden rows.
        if self.kept_rank() < self.config.rank {
            return None;
        }
        let r = self.kept_rank();
        let known_rows: Vec<usize> = (0..column.len()).filter(|i| known[*i]).collect();
        if known_rows.len() < 2 * r {
            return None;
        }
        let u_known = DMatrix::<f64>::from_fn(known_rows.len(), r, |i, j| self.u[(known_rows[i], j)] as f64);
        let c_known = DVector::<f64>::from_iterator(known_rows.len(), known_rows.iter().map(|i| column[*i] as f64));
        let svd = u_known.svd(true, true);
        let largest = svd.singular_values.max();
        let x = svd.solve(&c_known, PINV_TOLERANCE_REL * largest).ok()?;
        let mut out = column.to_vec();
        for (i, o) in out.iter_mut().enumerate() {
            if !known[i] {
                *o = (0..r).map(|j| self.u[(i, j)] as f64 * x[j]).sum::<f64>() as f32;
            }
        }
        Some(out)
    }
}

/// Ridge weight of the bootstrap's solves, relative to the mean squared singular value
/// of the system: enough to keep a barely determined row from extrapolating wildly,
/// small against the data.
const BOOTSTRAP_RIDGE_REL: f64 = 1e-3;

/// `argmin ‖A x − b‖² + λ‖x‖²` with λ relative to `AᵀA`'s mean diagonal; `None` if
/// the system is empty or singular.
fn least_squares(a: DMatrix<f64>, b: DVector<f64>) -> Option<DVector<f64>> {
    let n = a.ncols();
    let mut ata = a.tr_mul(&a);
    let lambda = BOOTSTRAP_RIDGE_REL * ata.trace() / n.max(1) as f64;
    if lambda.is_nan() || lambda <= 0.0 {
        return None;
    }
    for i in 0..n {
        ata[(i, i)] += lambda;
    }
    ata.cholesky().map(|c| c.solve(&a.tr_mul(&b)))
}
