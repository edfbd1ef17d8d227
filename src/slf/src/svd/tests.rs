use super::*;
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A patch-like matrix: rank-`true_rank` smooth structure with decaying weights, plus
/// noise of `noise` relative amplitude.
fn patch_matrix(rows: usize, cols: usize, true_rank: usize, noise: f64, seed: u64) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut a = DMatrix::zeros(rows, cols);
    for k in 0..true_rank {
        let weight = 0.5f64.powi(k as i32);
        let (fr, fc): (f64, f64) = (rng.random_range(0.5..3.0), rng.random_range(0.5..3.0));
        let (pr, pc): (f64, f64) = (rng.random_range(0.0..6.0), rng.random_range(0.0..6.0));
        for i in 0..rows {
            for j in 0..cols {
                a[(i, j)] += weight * (fr * i as f64 / rows as f64 * 6.0 + pr).sin() * (fc * j as f64 / cols as f64 * 6.0 + pc).cos();
            }
        }
    }
    for x in a.iter_mut() {
        *x += 1.0 + noise * rng.random_range(-1.0..1.0);
    }
    a
}

fn online_reconstruction(a: &DMatrix<f64>, config: OnlineSvdConfig, order: &[usize]) -> DMatrix<f64> {
    let mut svd = OnlineSvd::new(a.nrows(), config).unwrap();
    for &j in order {
        let col: Vec<f32> = a.column(j).iter().map(|x| *x as f32).collect();
        svd.update(j, &col).unwrap();
    }
    let mut out = DMatrix::zeros(a.nrows(), a.ncols());
    for j in 0..a.ncols() {
        let col = svd.reconstruct(j).unwrap();
        for i in 0..a.nrows() {
            out[(i, j)] = col[i] as f64;
        }
    }
    out
}

#[test]
fn an_exactly_low_rank_matrix_comes_back_to_f32_precision() {
    let a = patch_matrix(60, 40, 3, 0.0, 1);
    // rank 3 structure plus the constant offset: rank 4.
    let order: Vec<usize> = (0..40).collect();
    let back = online_reconstruction(&a, OnlineSvdConfig::new(4), &order);
    let err = relative_error(&back, &a);
    assert!(err < 1e-5, "relative error {err}");
}

#[test]
fn online_error_is_within_five_percent_of_the_batch_svd_of_the_same_rank() {
    let a = patch_matrix(120, 80, 8, 0.02, 2);
    let rank = 4;
    let batch = relative_error(&batch_rank_r(&a, rank), &a);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut ratios = Vec::new();
    for _ in 0..7 {
        let mut order: Vec<usize> = (0..a.ncols()).collect();
        for i in (1..order.len()).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        let online = relative_error(&online_reconstruction(&a, OnlineSvdConfig::new(rank), &order), &a);
        ratios.push(online / batch);
    }
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    eprintln!("online/batch ratios {ratios:?}");
    assert!(median >= 1.0 - 1e-6, "online cannot beat the optimum: {median}");
    assert!(median <= 1.05, "median ratio {median} (all {ratios:?})");
}

#[test]
fn twice_with_qr_stays_orthogonal_and_a_single_pass_drifts() {
    // Columns nearly inside the current span: the residual is tiny, so one projection
    // in f32 leaves a large relative component along U.
    let rows = 200;
    let run = |orth: Orthogonalisation| {
        let mut config = OnlineSvdConfig::new(4);
        config.orthogonalisation = orth;
        config.track_v = false;
        let mut svd = OnlineSvd::new(rows, config).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut worst = 0.0f64;
        for j in 0..1500 {
            let t = j as f64 * 0.01;
            let col: Vec<f32> = (0..rows)
                .map(|i| {
                    let x = i as f64 / rows as f64;
                    ((x * 3.0 + t).sin() + 0.5 * (x * 7.0 - t).cos() + 1e-4 * rng.random_range(-1.0..1.0)) as f32
                })
                .collect();
            svd.update(j, &col).unwrap();
            worst = worst.max(svd.orthogonality_error());
        }
        worst
    };
    let good = run(Orthogonalisation::TwiceWithQr { qr_every: 64 });
    let single = run(Orthogonalisation::SinglePass);
    eprintln!("orthogonality: twice+QR {good:e}, single pass {single:e}");
    assert!(good <= 1e-4, "twice with QR: {good}");
    assert!(single > good * 10.0, "single pass {single} vs {good}");
}

#[test]
fn imputed_columns_cost_little_and_none_is_lost() {
    let a = patch_matrix(100, 60, 5, 0.01, 5);
    let rank = 4;
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let complete = relative_error(&online_reconstruction(&a, OnlineSvdConfig::new(rank), &(0..60).collect::<Vec<_>>()), &a);
    let mut svd = OnlineSvd::new(100, OnlineSvdConfig::new(rank)).unwrap();
    let mut pending_seen = false;
    for j in 0..60 {
        // A contiguous block of rows hidden (a visibility mask), in half of the images.
        let start = rng.random_range(0..70);
        let known: Vec<bool> = (0..100).map(|i| j % 2 == 0 || !(start..start + 30).contains(&i)).collect();
        let col: Vec<f32> = a.column(j).iter().map(|x| *x as f32).collect();
        if svd.update_masked(j, &col, &known).unwrap() == Incorporated::Pending {
            pending_seen = true;
        }
    }
    assert!(pending_seen, "the first masked column arrives before the basis can fill it");
    svd.finish().unwrap();
    assert_eq!(svd.pending_count(), 0, "every column was filled and added");
    let mut back = DMatrix::zeros(100, 60);
    for j in 0..60 {
        let col = svd.reconstruct(j).unwrap();
        for i in 0..100 {
            back[(i, j)] = col[i] as f64;
        }
    }
    let masked = relative_error(&back, &a);
    eprintln!("imputation: masked {masked}, complete {complete}");
    assert!(masked <= 1.3 * complete, "masked {masked} vs complete {complete}");
}

#[test]
fn rows_hidden_in_the_first_images_are_filled_again_at_finish() {
    // Many rows per image (the re-imputation keeps them), each row hidden in a run of
    // the first images (a sweep that starts at grazing views), fitted below the data's
    // rank: the arrival fill extrapolates each row's basis from the views it is seen
    // in; the refill at finish predicts it from how the other rows vary.
    let (rows, cols, rank) = (600, 30, 4);
    let a = patch_matrix(rows, cols, 8, 0.002, 12);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut known = DMatrix::from_element(rows, cols, true);
    for i in 0..rows {
        let hidden = rng.random_range(0..12);
        for j in 0..hidden {
            known[(i, j)] = false;
        }
    }
    let (ratio, masked, complete) = checks::imputation_ratio(&a, &known, rank).unwrap();
    eprintln!("refill: masked {masked}, complete {complete}, ratio {ratio}");
    assert!(ratio <= 1.3, "masked {masked} vs complete {complete}");
}

#[test]
fn a_stream_with_no_complete_column_bootstraps_its_basis() {
    // Four smooth terms and the constant offset: rank 5, fitted at rank 5 (a rank
    // below the data's makes the hidden block an extrapolation of what was dropped).
    let a = patch_matrix(90, 48, 4, 0.005, 8);
    let rank = 5;
    let complete = relative_error(&online_reconstruction(&a, OnlineSvdConfig::new(rank), &(0..48).collect::<Vec<_>>()), &a);
    let mut svd = OnlineSvd::new(90, OnlineSvdConfig::new(rank)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for j in 0..48 {
        let start = rng.random_range(0..70);
        let known: Vec<bool> = (0..90).map(|i| !(start..start + 20).contains(&i)).collect();
        let col: Vec<f32> = a.column(j).iter().map(|x| *x as f32).collect();
        svd.update_masked(j, &col, &known).unwrap();
    }
    svd.finish().unwrap();
    assert_eq!(svd.pending_count(), 0);
    let mut back = DMatrix::zeros(90, 48);
    for j in 0..48 {
        let col = svd.reconstruct(j).unwrap();
        for i in 0..90 {
            back[(i, j)] = col[i] as f64;
        }
    }
    let masked = relative_error(&back, &a);
    assert!(masked <= 1.5 * complete.max(0.005), "masked {masked} vs complete {complete}");
}

#[test]
fn bad_columns_are_refused_with_their_reason() {
    let mut svd = OnlineSvd::new(3, OnlineSvdConfig::new(1)).unwrap();
    assert_eq!(svd.update(0, &[1.0, 2.0]), Err(SvdError::ColumnLength { expected: 3, found: 2 }));
    assert!(matches!(svd.update(0, &[1.0, f32::NAN, 2.0]), Err(SvdError::NotFinite { row: 1, .. })));
    assert_eq!(svd.update_masked(0, &[1.0, 2.0, 3.0], &[true]), Err(SvdError::MaskLength { expected: 3, found: 1 }));
    assert!(OnlineSvd::new(3, OnlineSvdConfig { working_rank: 0, ..OnlineSvdConfig::new(1) }).is_err());
    // A masked NaN is ignored: it is missing, not wrong.
    assert!(svd.update_masked(0, &[1.0, f32::NAN, 2.0], &[true, false, true]).is_ok());
}



#[test]
fn a_patch_with_fewer_rows_than_the_working_rank_keeps_at_most_its_rows() {
    // Six rows (two vertices × RGB) against a working rank of 8: before the cap, the
    // kept rank passed the row count and the periodic QR indexed past its factor.
    let a = patch_matrix(6, 200, 6, 0.05, 9);
    let mut svd = OnlineSvd::new(6, OnlineSvdConfig::new(4)).unwrap();
    for j in 0..a.ncols() {
        let col: Vec<f32> = a.column(j).iter().map(|x| *x as f32).collect();
        svd.update(j, &col).unwrap();
        assert!(svd.kept_rank() <= 6, "kept rank {} after {} updates", svd.kept_rank(), j + 1);
    }
    assert!(svd.orthogonality_error() < 1e-4);
    let back = svd.reconstruct(17).unwrap();
    let err: f64 = back.iter().zip(a.column(17).iter()).map(|(b, x)| (*b as f64 - x).powi(2)).sum::<f64>().sqrt();
    assert!(err < 0.2 * a.column(17).norm(), "rank-4 reconstruction error {err}");
}
