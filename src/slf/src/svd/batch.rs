//! The batch SVD the online one is judged against, and the error measure.

use nalgebra::DMatrix;

/// The best rank-`r` approximation of `a` (Eckart–Young), in `f64`.
pub fn batch_rank_r(a: &DMatrix<f64>, rank: usize) -> DMatrix<f64> {
    let svd = a.clone().svd(true, true);
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(v)) => (u, v),
        _ => unreachable!("svd was asked for both factors"),
    };
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|x, y| svd.singular_values[*y].total_cmp(&svd.singular_values[*x]));
    let mut out = DMatrix::zeros(a.nrows(), a.ncols());
    for &j in order.iter().take(rank) {
        out += svd.singular_values[j] * u.column(j) * vt.row(j);
    }
    out
}

/// `‖â − a‖_F / ‖a‖_F`.
pub fn relative_error(approx: &DMatrix<f64>, exact: &DMatrix<f64>) -> f64 {
    (approx - exact).norm() / exact.norm().max(f64::MIN_POSITIVE)
}
