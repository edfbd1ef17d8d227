//! Per-component gain of an S-matrix under additive independent noise σ²: one source
//! at a time gives each component variance σ²; demultiplexing gives the covariance
//! σ²(SᵀS)⁻¹, so the gain in standard deviation, averaged over components, is
//! `√(m / tr((SᵀS)⁻¹))`. With `SᵀS = ((m+1)/4)(I+J)` that is `(m+1)/(2√m)`.

use nalgebra::DMatrix;

use super::{s_matrix, HadamardSMatrix, SMatrixError};
use crate::hadamard::Construction;

/// The orders image-formation.md lists, one or two per construction:
/// Sylvester 15, 31; Paley I 19, 43; Paley II 27 (q = 13); Paley II 35 (q = 17);
/// Kronecker 39 (2 ⊗ Paley I q = 19).
pub const S_MATRIX_GAIN_CHECK_ORDERS: [usize; 7] = [15, 31, 19, 43, 27, 35, 39];

/// One order's gain check.
#[derive(Debug, Clone, PartialEq)]
pub struct SMatrixGainRow {
    pub order_m: usize,
    pub construction: Construction,
    /// `√(m / tr((SᵀS)⁻¹))`, with the inverse computed numerically.
    pub gain: f64,
    /// `(m + 1)/(2√m)`.
    pub expected_gain: f64,
    pub abs_error: f64,
}

/// Builds each order's S-matrix, checks `SᵀS` exactly (an error names the order and
/// construction that fails), and measures the gain.
pub fn s_matrix_gain_report(orders: &[usize]) -> Result<Vec<SMatrixGainRow>, SMatrixError> {
    if orders.is_empty() {
        return Err(SMatrixError::NoOrders);
    }
    orders
        .iter()
        .map(|&order_m| {
            let s = s_matrix(order_m)?;
            let gain = numeric_gain(&s)?;
            let expected_gain = (order_m as f64 + 1.0) / (2.0 * (order_m as f64).sqrt());
            Ok(SMatrixGainRow {
                order_m,
                construction: s.construction,
                gain,
                expected_gain,
                abs_error: (gain - expected_gain).abs(),
            })
        })
        .collect()
}

/// `max |gain − (m+1)/(2√m)|` over `orders` (see `S_MATRIX_GAIN_CHECK_ORDERS`).
pub fn s_matrix_gain_error_max(orders: &[usize]) -> Result<f64, SMatrixError> {
    Ok(s_matrix_gain_report(orders)?
        .iter()
        .map(|row| row.abs_error)
        .fold(0.0, f64::max))
}

fn numeric_gain(s: &HadamardSMatrix) -> Result<f64, SMatrixError> {
    let entries: DMatrix<f64> = s.entries.map(f64::from);
    let gram = entries.transpose() * &entries;
    let inverse = gram
        .cholesky()
        .ok_or_else(|| SMatrixError::IdentityFails {
            order_m: s.order_m,
            construction: s.construction.to_string(),
            reason: "SᵀS is not positive definite".into(),
        })?
        .inverse();
    Ok((s.order_m as f64 / inverse.trace()).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_match_the_closed_form_and_name_their_constructions() {
        let report = s_matrix_gain_report(&S_MATRIX_GAIN_CHECK_ORDERS).unwrap();
        let names: Vec<String> = report.iter().map(|r| r.construction.to_string()).collect();
        assert_eq!(
            names,
            [
                "Sylvester 2^4",
                "Sylvester 2^5",
                "Paley I q=19",
                "Paley I q=43",
                "Paley II q=13",
                "Paley II q=17",
                "Kronecker (Sylvester 2^1) ⊗ (Paley I q=19)",
            ]
        );
        let worst = s_matrix_gain_error_max(&S_MATRIX_GAIN_CHECK_ORDERS).unwrap();
        assert!(worst < 1e-12, "worst gain error {worst}");
        // m = 15: 16 / (2·√15) = 2.0656.
        assert!((report[0].gain - 2.065_591_117_977_289).abs() < 1e-12);
    }

    #[test]
    fn orders_without_an_s_matrix_are_errors() {
        assert_eq!(
            s_matrix_gain_error_max(&[15, 9]),
            Err(SMatrixError::OrderNotThreeModFour { order_m: 9 })
        );
        assert_eq!(s_matrix_gain_error_max(&[]), Err(SMatrixError::NoOrders));
    }
}
