//! Rendered boards are detected with the right ids, no extras, hamming 0, and corners
//! where the board geometry puts them.

use crate::common::{blur_121, board_3x4, dist, scale_nearest};
use vilcap_apriltag::{Board, Detector, DetectorConfig, GrayImage, RenderScale};

/// Detects `img` and checks it against `board` rendered at `scale`, then resampled by
/// `factor`. Returns the largest and the mean corner error (pixels).
fn check(
    board: &Board,
    scale: &RenderScale,
    factor: f64,
    img: &GrayImage,
    config: &DetectorConfig,
) -> (f64, f64) {
    let mut det = Detector::new(config).unwrap();
    let found = det.detect(img).unwrap();
    let mut ids: Vec<u32> = found.iter().map(|d| d.id).collect();
    ids.sort_unstable();
    assert_eq!(
        ids,
        board.tag_ids().collect::<Vec<_>>(),
        "ids seen exactly once each"
    );
    let (mut max_err, mut sum_err) = (0.0f64, 0.0);
    for d in &found {
        assert_eq!(d.hamming, 0, "tag {}", d.id);
        assert!(
            d.decision_margin > 50.0,
            "tag {} margin {}",
            d.id,
            d.decision_margin
        );
        let corners = board.tag_corners_m(d.id).unwrap();
        for (k, (c, seen)) in corners.iter().zip(&d.corners_px).enumerate() {
            let want = scale.to_px([c.x, c.y]).map(|v| v * factor);
            let e = dist(want, *seen);
            assert!(
                e < 1.0,
                "tag {} corner {k}: want {want:?}, got {seen:?}",
                d.id
            );
            max_err = max_err.max(e);
            sum_err += e;
        }
        let c = board.tag_center_m(d.id).unwrap();
        let want = scale.to_px([c.x, c.y]).map(|v| v * factor);
        assert!(dist(want, d.center_px) < 1.0, "tag {} centre", d.id);
    }
    let mean = sum_err / (4 * found.len()) as f64;
    eprintln!("factor {factor}: corner error max {max_err:.3} px, mean {mean:.3} px");
    (max_err, mean)
}

#[test]
fn sharp_board_render_detects_all_tags_at_their_corners() {
    let board = board_3x4();
    let scale = RenderScale::per_cell(&board, 8, 3).unwrap();
    let img = board.render(&scale).unwrap();
    let (_, mean) = check(&board, &scale, 1.0, &img, &DetectorConfig::default());
    // Edges lie on pixel boundaries, so this also pins the pixel convention: with
    // pixel centres at integers instead, every corner would be off by ~0.5 px.
    assert!(mean < 0.25, "mean corner error {mean}");
}

#[test]
fn blurred_board_render_is_detected() {
    let board = board_3x4();
    let scale = RenderScale::per_cell(&board, 8, 3).unwrap();
    let img = blur_121(&board.render(&scale).unwrap());
    check(&board, &scale, 1.0, &img, &DetectorConfig::default());
}

#[test]
fn board_scaled_by_1_5_nearest_is_detected() {
    let board = board_3x4();
    let scale = RenderScale::per_cell(&board, 8, 3).unwrap();
    let img = scale_nearest(&board.render(&scale).unwrap(), 1.5);
    check(&board, &scale, 1.5, &img, &DetectorConfig::default());
}

#[test]
fn scaled_and_blurred_board_without_decimation_is_detected() {
    let board = board_3x4();
    let scale = RenderScale::per_cell(&board, 6, 2).unwrap();
    let img = blur_121(&scale_nearest(&board.render(&scale).unwrap(), 1.5));
    let config = DetectorConfig {
        quad_decimate: 1.0,
        nthreads: 2,
        ..DetectorConfig::default()
    };
    check(&board, &scale, 1.5, &img, &config);
}

/// A print-style scale (300 dpi) where cells are not whole pixels, and ids not from 0.
#[test]
fn board_at_300_dpi_with_offset_ids_is_detected() {
    let board = Board {
        rows: 2,
        cols: 3,
        tag_size_m: 0.03,
        tag_spacing_m: 0.012,
        first_id: 100,
    };
    let scale = RenderScale {
        px_per_m: 300.0 / 0.0254,
        margin_m: 0.01,
    };
    let img = board.render(&scale).unwrap();
    check(&board, &scale, 1.0, &img, &DetectorConfig::default());
}

/// Pins libapriltag's corner bias relative to the crate's pixel convention (documented
/// on `GrayImage`): for an exact render without decimation every coordinate comes out
/// 0.01 to 0.17 px too small (most by exactly 0.125). If a library upgrade changes
/// that, the pose solver's model must change.
#[test]
fn corner_bias_without_decimation_is_about_minus_one_eighth_pixel() {
    let board = board_3x4();
    let scale = RenderScale::per_cell(&board, 8, 3).unwrap();
    let img = board.render(&scale).unwrap();
    let config = DetectorConfig {
        quad_decimate: 1.0,
        ..DetectorConfig::default()
    };
    let found = Detector::new(&config).unwrap().detect(&img).unwrap();
    assert_eq!(found.len(), 12);
    let mut residuals = Vec::new();
    for d in &found {
        let corners = board.tag_corners_m(d.id).unwrap();
        for (c, seen) in corners.iter().zip(&d.corners_px) {
            let want = scale.to_px([c.x, c.y]);
            for axis in 0..2 {
                residuals.push(seen[axis] - want[axis]);
            }
        }
    }
    let mean = residuals.iter().sum::<f64>() / residuals.len() as f64;
    assert!((-0.15..-0.08).contains(&mean), "mean residual {mean}");
    // Every corner is too small, never by more than 0.2 px, on either axis.
    assert!(
        residuals.iter().all(|r| (-0.2..0.0).contains(r)),
        "{residuals:?}"
    );
}
