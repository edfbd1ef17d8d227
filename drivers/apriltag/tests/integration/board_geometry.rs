//! Board geometry, validation and rendering, without the detector.

use crate::common::board_3x4;
use vilcap_apriltag::{AprilTagError, Board, RenderScale, BLACK, WHITE};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn tag_positions_and_corners_are_row_major_in_metres() {
    let b = board_3x4();
    assert_eq!(b.tag_position(0), Some((0, 0)));
    assert_eq!(b.tag_position(5), Some((1, 1)));
    assert_eq!(b.tag_position(11), Some((2, 3)));
    assert_eq!(b.tag_position(12), None);
    // Tag 5: row 1, col 1; its black square spans 0.05..0.09 on both axes.
    let corners = b.tag_corners_m(5).unwrap();
    let want = [[0.05, 0.09], [0.09, 0.09], [0.09, 0.05], [0.05, 0.05]];
    for (c, w) in corners.iter().zip(want) {
        assert!(
            close(c.x, w[0]) && close(c.y, w[1]) && c.z == 0.0,
            "{c:?} vs {w:?}"
        );
    }
    let pose = b.board_from_tag(5).unwrap();
    assert!(close(pose.translation.x, 0.07) && close(pose.translation.y, 0.07));
    assert!(pose.rotation.angle() == 0.0);
    let [w, h] = b.extent_m();
    assert!(close(w, 0.19) && close(h, 0.14));
    assert!(matches!(
        b.tag_corners_m(12),
        Err(AprilTagError::InvalidBoard { .. })
    ));
}

#[test]
fn invalid_boards_are_refused() {
    let ok = board_3x4();
    assert!(ok.validate().is_ok());
    let bad = [
        Board {
            rows: 0,
            ..ok.clone()
        },
        Board {
            tag_size_m: 0.0,
            ..ok.clone()
        },
        Board {
            tag_size_m: f64::NAN,
            ..ok.clone()
        },
        // One cell of gap would cover half of each neighbour's white ring.
        Board {
            tag_spacing_m: 0.005,
            ..ok.clone()
        },
        // 12 ids from 580 run past tag36h11's 587 codes.
        Board {
            first_id: 580,
            ..ok.clone()
        },
    ];
    for b in bad {
        assert!(
            matches!(b.validate(), Err(AprilTagError::InvalidBoard { .. })),
            "{b:?}"
        );
    }
}

#[test]
fn render_has_exact_size_and_cells_where_the_geometry_says() {
    let b = board_3x4();
    let scale = RenderScale::per_cell(&b, 8, 3).unwrap();
    let img = b.render(&scale).unwrap();
    // (0.19 + 2 * 0.015) m and (0.14 + 2 * 0.015) m at 1600 px/m.
    assert_eq!((img.width, img.height), (352, 272));
    // Tag 0's black square starts at pixel 24 (margin 3 cells x 8 px).
    assert_eq!(img.get(23, 30), Some(WHITE));
    assert_eq!(img.get(24, 30), Some(BLACK));
    assert_eq!(img.get(24 + 63, 30), Some(BLACK));
    assert_eq!(img.get(24 + 64, 30), Some(WHITE));
    // Between tags 0 and 1: two white cells (pixels 88..104).
    assert!((88..104).all(|x| img.get(x, 60) == Some(WHITE)));
    assert_eq!(img.get(104, 60), Some(BLACK));
    assert!(img.pixels.iter().all(|&p| p == BLACK || p == WHITE));
}

#[test]
fn bad_render_settings_are_typed_errors() {
    let b = board_3x4();
    let thin_margin = RenderScale {
        px_per_m: 1000.0,
        margin_m: 0.001,
    };
    assert!(matches!(
        b.render(&thin_margin),
        Err(AprilTagError::InvalidRender { .. })
    ));
    let zero = RenderScale {
        px_per_m: 0.0,
        margin_m: 0.01,
    };
    assert!(matches!(
        b.render(&zero),
        Err(AprilTagError::InvalidRender { .. })
    ));
    let huge = RenderScale {
        px_per_m: 1e9,
        margin_m: 0.01,
    };
    assert!(matches!(
        b.render(&huge),
        Err(AprilTagError::InvalidRender { .. })
    ));
}
