//! The online SVD's figures, measured on whatever data the caller brings (the bench
//! brings patches of the twin's renders): error against the batch SVD over random
//! image orders, orthogonality in `f32` over a long stream, and the cost of imputing
//! masked samples.

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::batch::{batch_rank_r, relative_error};
use super::online::{OnlineSvd, OnlineSvdConfig, Orthogonalisation};
use super::SvdError;

#[derive(Debug, Clone, PartialEq)]
pub struct OrderCheck {
    /// Online error / batch error, median over the random orders.
    pub median_ratio: f64,
    /// The same for the columns in their given (sorted) order.
    pub sorted_order_ratio: f64,
    pub batch_rel_error: f64,
    pub ratios: Vec<f64>,
}

/// Online (rank `rank`, working rank `2·rank`) against batch, over `orders` random
/// column orders from `seed`.
pub fn order_check(a: &DMatrix<f64>, rank: usize, orders: usize, seed: u64) -> Result<OrderCheck, SvdError> {
    let batch = relative_error(&batch_rank_r(a, rank), a);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let sorted: Vec<usize> = (0..a.ncols()).collect();
    let sorted_order_ratio = online_error(a, OnlineSvdConfig::new(rank), &sorted, None)? / batch;
    let mut ratios = Vec::with_capacity(orders);
    for _ in 0..orders {
        let mut order = sorted.clone();
        for i in (1..order.len()).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        ratios.push(online_error(a, OnlineSvdConfig::new(rank), &order, None)? / batch);
    }
    let mut sorted_ratios = ratios.clone();
    sorted_ratios.sort_by(f64::total_cmp);
    let median_ratio = if sorted_ratios.is_empty() {
        f64::NAN
    } else if sorted_ratios.len() % 2 == 1 {
        sorted_ratios[sorted_ratios.len() / 2]
    } else {
        (sorted_ratios[sorted_ratios.len() / 2 - 1] + sorted_ratios[sorted_ratios.len() / 2]) / 2.0
    };
    Ok(OrderCheck { median_ratio, sorted_order_ratio, batch_rel_error: batch, ratios })
}

/// `‖Â − A‖/‖A‖` over every entry, after the columns are added in `order` (with
/// `known` masks, column-major like `a`, where given).
pub fn online_error(a: &DMatrix<f64>, config: OnlineSvdConfig, order: &[usize], known: Option<&DMatrix<bool>>) -> Result<f64, SvdError> {
    let mut svd = OnlineSvd::new(a.nrows(), config)?;
    for &j in order {
        let col: Vec<f32> = a.column(j).iter().map(|x| *x as f32).collect();
        match known {
            Some(mask) => {
                let k: Vec<bool> = mask.column(j).iter().copied().collect();
                svd.update_masked(j, &col, &k)?;
            }
            None => svd.update(j, &col)?,
        }
    }
    svd.finish()?;
    let mut back = DMatrix::zeros(a.nrows(), a.ncols());
    for j in 0..a.ncols() {
        // A column still pending was never added: its error is its whole norm, so a
        // lost image shows in the figure rather than vanishing from it.
        if let Ok(col) = svd.reconstruct(j) {
            for i in 0..a.nrows() {
                back[(i, j)] = col[i] as f64;
            }
        }
    }
    Ok(relative_error(&back, a))
}

/// The largest `‖UᵀU − I‖_F` over a stream of `columns` updates.
pub fn orthogonality_max(columns: impl Iterator<Item = Vec<f32>>, rows: usize, rank: usize, orthogonalisation: Orthogonalisation) -> Result<f64, SvdError> {
    let mut config = OnlineSvdConfig::new(rank);
    config.orthogonalisation = orthogonalisation;
    config.track_v = false;
    let mut svd = OnlineSvd::new(rows, config)?;
    let mut worst = 0.0f64;
    for (j, col) in columns.enumerate() {
        svd.update(j, &col)?;
        worst = worst.max(svd.orthogonality_error());
    }
    Ok(worst)
}

/// Error with masks over error with complete data (same order, same rank).
pub fn imputation_ratio(a: &DMatrix<f64>, known: &DMatrix<bool>, rank: usize) -> Result<(f64, f64, f64), SvdError> {
    let order: Vec<usize> = (0..a.ncols()).collect();
    let complete = online_error(a, OnlineSvdConfig::new(rank), &order, None)?;
    let masked = online_error(a, OnlineSvdConfig::new(rank), &order, Some(known))?;
    Ok((masked / complete, masked, complete))
}

/// Orthogonality in `f32` of both variants over one stream.
pub fn orthogonality_pair(make_stream: impl Fn() -> Box<dyn Iterator<Item = Vec<f32>>>, rows: usize, rank: usize) -> Result<(f64, f64), SvdError> {
    let twice = orthogonality_max(make_stream(), rows, rank, Orthogonalisation::TwiceWithQr { qr_every: 64 })?;
    let single = orthogonality_max(make_stream(), rows, rank, Orthogonalisation::SinglePass)?;
    Ok((twice, single))
}
