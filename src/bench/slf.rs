//! The SLF core's figures that exist so far: the online SVD against the batch SVD of
//! the same rank over random image orders, its orthogonality in `f32` over a long
//! stream (and the single-pass variant's drift), and the cost of imputing the samples
//! the twin's visibility hides. The data are the twin's ground-truth renders of the
//! object under a real probe (slf_data.rs); the held-out, speed and viewer figures join
//! them with the SLF pipeline.

use crate::bench::figure::{Bound, Figure, Kind};
use crate::bench::slf_heldout;
use crate::bench::slf_data::{complete_rows, hemisphere_views, load_probe, render_views};
use nalgebra::DMatrix;
use vilcap_slf::svd::checks::{imputation_ratio, order_check, orthogonality_pair};

pub const TRAINING_VIEWS: usize = 80;
pub const VIEW_SIZE_PX: u32 = 64;
pub const RANK: usize = 4;
pub const RANDOM_ORDERS: usize = 20;
pub const ORTHOGONALITY_UPDATES: usize = 10_000;
/// The lowest view elevation: a pan/tilt cannot look at the object from below its board.
pub const MIN_ELEVATION_RAD: f64 = 0.17;
/// The views of the SVD's complete patch (see `figures`).
pub const CAP_MIN_ELEVATION_RAD: f64 = 0.70;

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    out.extend(crate::bench::slf_speed::figures(accuracy, timing)?);
    if !accuracy {
        return Ok(out);
    }
    let (probe, zeroed) = load_probe()?;
    out.push(Figure::new("probe_texels_zeroed", zeroed as f64, "texels", Bound::Reported, Kind::Accuracy));
    let views = hemisphere_views(TRAINING_VIEWS, MIN_ELEVATION_RAD, 0.0);
    let data = render_views(&views, VIEW_SIZE_PX, 0.3, &probe)?;
    // The training views above 40° elevation: the vertices of the object's top are
    // seen in all of them, away from any silhouette.
    let cap: Vec<usize> = (0..views.len()).filter(|j| views[*j][2] >= CAP_MIN_ELEVATION_RAD.sin()).collect();
    let (a, vertices) = complete_rows(&data, &cap);
    out.push(Figure::new("svd_patch_vertices", vertices.len() as f64, "vertices", Bound::Reported, Kind::Accuracy));
    out.push(Figure::new("svd_patch_views", cap.len() as f64, "views", Bound::Reported, Kind::Accuracy));
    if vertices.len() < 2 * RANK {
        return Err(format!("only {} vertices are seen in every view; the SVD figures need {}", vertices.len(), 2 * RANK));
    }
    let order = order_check(&a, RANK, RANDOM_ORDERS, 2007).map_err(|e| e.to_string())?;
    out.push(Figure::new("svd_error_ratio", order.median_ratio, "ratio", Bound::AtMost(1.05), Kind::Accuracy));
    out.push(Figure::new("svd_error_ratio_sorted_order", order.sorted_order_ratio, "ratio", Bound::Reported, Kind::Accuracy));
    out.push(Figure::new("svd_batch_rel_error", order.batch_rel_error, "ratio", Bound::Reported, Kind::Accuracy));

    let rows = a.nrows();
    let stream = || -> Box<dyn Iterator<Item = Vec<f32>>> {
        let a = a.clone();
        // The training images again and again, each time with 1 % multiplicative
        // noise drawn from its index: a long capture of a patch that never repeats
        // exactly.
        Box::new((0..ORTHOGONALITY_UPDATES).map(move |k| {
            let j = k % a.ncols();
            (0..a.nrows()).map(|i| (a[(i, j)] * (1.0 + 0.01 * hash_unit(k as u64 * 1_000_003 + i as u64))) as f32).collect()
        }))
    };
    let (twice, single) = orthogonality_pair(stream, rows, RANK).map_err(|e| e.to_string())?;
    out.push(Figure::new("svd_orthogonality_f32_max", twice, "frobenius", Bound::AtMost(1e-4), Kind::Accuracy));
    out.push(Figure::new("svd_orthogonality_f32_single_pass_max", single, "frobenius", Bound::AtLeast(1e-4), Kind::Accuracy));

    out.extend(slf_heldout::figures_at(0.3, &probe, &views, &data, true, VIEW_SIZE_PX, MIN_ELEVATION_RAD)?);
    let glossy = render_views(&views, VIEW_SIZE_PX, 0.1, &probe)?;
    out.extend(slf_heldout::figures_at(0.1, &probe, &views, &glossy, false, VIEW_SIZE_PX, MIN_ELEVATION_RAD)?);

    out.extend(imputation_figures(&data, &a, &vertices, &cap)?);
    Ok(out)
}

/// [imputation_error_ratio]: the cap patch's complete matrix (every entry known, so
/// the truth under a mask is known too), once streamed complete and once with the
/// twin's visibility masks borrowed from partly seen vertices (`borrowed_masks`),
/// both through the online SVD at rank `RANK` in the same order. The error of each is
/// `√Σ(ŷ−y)²/√Σy²` over every entry of the matrix (the known and the hidden ones alike)
/// against the complete data; the figure is masked over complete.
fn imputation_figures(data: &crate::bench::slf_data::ViewData, a: &DMatrix<f64>, vertices: &[usize], cap: &[usize]) -> Result<Vec<Figure>, String> {
    let known = borrowed_masks(data, vertices, cap)?;
    let (ratio, masked, complete) = imputation_ratio(a, &known, RANK).map_err(|e| e.to_string())?;
    let hidden = known.iter().filter(|k| !**k).count() as f64 / known.len() as f64;
    Ok(vec![
        Figure::new("imputation_error_ratio", ratio, "ratio", Bound::AtMost(1.3), Kind::Accuracy),
        Figure::new("imputation_masked_rel_error", masked, "ratio", Bound::Reported, Kind::Accuracy),
        Figure::new("imputation_complete_rel_error", complete, "ratio", Bound::Reported, Kind::Accuracy),
        Figure::new("imputation_hidden_share", hidden, "ratio", Bound::Reported, Kind::Accuracy),
    ])
}

/// The complete rows' masks taken from vertices the twin sees only in part of the
/// views (between 50 % and 95 % of them): real occlusion patterns over a matrix whose
/// hidden entries are known, so the imputation's error can be measured.
fn borrowed_masks(data: &crate::bench::slf_data::ViewData, complete: &[usize], cap: &[usize]) -> Result<DMatrix<bool>, String> {
    let views = cap.len();
    let partial: Vec<usize> = (0..data.vertex_count)
        .filter(|v| {
            let seen = cap.iter().filter(|j| data.seen[(3 * v, **j)]).count() as f64 / views as f64;
            (0.5..0.95).contains(&seen)
        })
        .collect();
    if partial.is_empty() {
        return Err("no partly seen vertex to borrow a visibility mask from".into());
    }
    let mut known = DMatrix::from_element(3 * complete.len(), views, true);
    for r in 0..complete.len() {
        let donor = partial[(r * 7919) % partial.len()];
        for c in 0..3 {
            for (k, j) in cap.iter().enumerate() {
                known[(3 * r + c, k)] = data.seen[(3 * donor, *j)];
            }
        }
    }
    Ok(known)
}

/// A deterministic number in [−1, 1) from an integer.
fn hash_unit(x: u64) -> f64 {
    use vilcap_twin::hash::{splitmix64, unit_from_hash};
    2.0 * unit_from_hash(splitmix64(x)) - 1.0
}

