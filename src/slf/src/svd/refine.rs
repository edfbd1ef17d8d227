//! Re-imputation at `finish`: the hidden entries filled again with everything the
//! patch saw, and the factorisation rebuilt from the completed images.
//!
//! A column filled on arrival is filled through the basis of that moment, and a row
//! hidden in the first images (the grazing views come first in a sweep) has its basis
//! row set by the guesses that fill them. Even the best rank-`r` fit of the known
//! entries extrapolates such a row badly: its coefficients are fitted to the views
//! that see it and the low-rank model's residual is not the same in the views that do
//! not. What predicts a row's hidden views is how the other rows vary between those
//! views and the ones it is known in: each row (one sample's values over the images)
//! is taken as a draw of a Gaussian whose mean and covariance over the images come
//! from all the rows, and its hidden entries are set to their conditional mean given
//! its known ones (`μ₋ + Σ₋₊ (Σ₊₊ + λI)⁻¹ (a₊ − μ₊)`), the moments re-estimated from
//! the filled matrix and the fill repeated (an EM for a Gaussian with missing
//! values). The covariance over `n` images needs many more rows than images: images
//! are kept (their known entries) only while the patch has `ROWS_PER_IMAGE` rows per
//! image; past that, the arrival fill stands and the kept images are released.

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};

use super::error::SvdError;
use super::online::OnlineSvd;

/// An image as it arrived: its known entries (hidden ones are 0) and which they are.
#[derive(Debug, Clone)]
pub(crate) struct KeptColumn {
    pub(crate) id: usize,
    pub(crate) column: Vec<f32>,
    pub(crate) known: Vec<bool>,
}

/// Rows per kept image: below it the covariance over the images is not estimated well
/// enough to predict from.
pub const ROWS_PER_IMAGE: usize = 4;
/// Rounds of the conditional fill and the moments' re-estimation.
const ROUNDS: usize = 30;
/// Ridge on the known block of the covariance, relative to its mean variance.
const RIDGE_REL: f64 = 1e-5;

impl OnlineSvd {
    /// Keep an image for the re-imputation at `finish`, or release them all once there
    /// are too many for the rows.
    pub(super) fn keep_column(&mut self, id: usize, column: &[f32], known: &[bool]) {
        let rows = self.rows();
        let Some(kept) = self.kept.as_mut() else { return };
        if (kept.len() + 1) * ROWS_PER_IMAGE > rows {
            self.kept = None;
            return;
        }
        kept.push(KeptColumn { id, column: column.to_vec(), known: known.to_vec() });
    }

    /// Fill the hidden entries of the kept images again by the rows' conditional mean
    /// and rebuild the factorisation from the completed images, in their order.
    pub(super) fn refine_imputation(&mut self) -> Result<(), SvdError> {
        let Some(kept) = self.kept.as_ref() else { return Ok(()) };
        if kept.iter().all(|c| c.known.iter().all(|k| *k)) || kept.len() != self.column_ids.len() {
            return Ok(());
        }
        let Some(order) = self.column_ids.iter().map(|id| kept.iter().position(|c| c.id == *id)).collect::<Option<Vec<usize>>>() else { return Ok(()) };
        let (m, n) = (self.rows(), order.len());
        let mut f = DMatrix::<f64>::zeros(m, n);
        for (j, &c) in order.iter().enumerate() {
            let col = &kept[c];
            let back = self.reconstruct_working_row(j);
            for i in 0..m {
                f[(i, j)] = if col.known[i] { col.column[i] as f64 } else { back[i] };
            }
        }
        // Rows with the same hidden images share one regression.
        let mut groups: HashMap<Vec<bool>, Vec<usize>> = HashMap::new();
        for i in 0..m {
            let mask: Vec<bool> = order.iter().map(|c| kept[*c].known[i]).collect();
            if mask.iter().any(|k| !*k) {
                groups.entry(mask).or_default().push(i);
            }
        }
        for _ in 0..ROUNDS {
            let mu = DVector::from_fn(n, |j, _| f.column(j).mean());
            let mut d = f.clone();
            for j in 0..n {
                d.column_mut(j).add_scalar_mut(-mu[j]);
            }
            let cov = d.tr_mul(&d) / m as f64;
            let ridge = RIDGE_REL * cov.trace() / n as f64;
            if ridge.is_nan() || ridge <= 0.0 {
                break;
            }
            for (mask, rows) in &groups {
                let known: Vec<usize> = (0..n).filter(|j| mask[*j]).collect();
                let hidden: Vec<usize> = (0..n).filter(|j| !mask[*j]).collect();
                if known.is_empty() {
                    for &i in rows {
                        for &h in &hidden {
                            f[(i, h)] = mu[h];
                        }
                    }
                    continue;
                }
                let mut ckk = DMatrix::from_fn(known.len(), known.len(), |x, y| cov[(known[x], known[y])]);
                for x in 0..known.len() {
                    ckk[(x, x)] += ridge;
                }
                let ckh = DMatrix::from_fn(known.len(), hidden.len(), |x, y| cov[(known[x], hidden[y])]);
                let Some(ch) = ckk.cholesky() else { continue };
                // (Σ₊₊ + λI)⁻¹ Σ₊₋: the regression of the hidden images on the known.
                let b = ch.solve(&ckh);
                for &i in rows {
                    let dk = DVector::from_iterator(known.len(), known.iter().map(|j| f[(i, *j)] - mu[*j]));
                    let pred = b.tr_mul(&dk);
                    for (y, &h) in hidden.iter().enumerate() {
                        f[(i, h)] = mu[h] + pred[y];
                    }
                }
            }
        }
        let ids = self.column_ids.clone();
        self.reset_factorisation();
        for (j, id) in ids.into_iter().enumerate() {
            let col: Vec<f32> = f.column(j).iter().map(|x| *x as f32).collect();
            self.update(id, &col)?;
        }
        Ok(())
    }
}
