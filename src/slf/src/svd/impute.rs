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
//! and the completed column is added as any other. Columns that arrive earlier wait,
//! and are filled as soon as the basis allows; none is dropped.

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
const PINV_TOLERANCE_REL: f64 = 1e-6;

impl OnlineSvd {
    /// Add a column whose rows where `known` is false are missing (their values are
    /// ignored).
    pub fn update_masked(&mut self, id: usize, column: &[f32], known: &[bool]) -> Result<Incorporated, SvdError> {
        if known.len() != column.len() {
            return Err(SvdError::MaskLength { expected: column.len(), found: known.len() });
        }
        let sanitized: Vec<f32> = column.iter().zip(known).map(|(v, k)| if *k { *v } else { 0.0 }).collect();
        self.check_column(&sanitized)?;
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
                Ok(Incorporated::Pending)
            }
        }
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
        let r = self.config.rank;
        let known_rows: Vec<usize> = (0..column.len()).filter(|i| known[*i]).collect();
        if self.kept_rank() < r || known_rows.len() < 2 * r {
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
