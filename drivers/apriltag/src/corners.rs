//! From libapriltag's detections to the corners a pose is solved from: OpenCV's pixel
//! convention, optionally a bias, optionally `cv::cornerSubPix`.
//!
//! Conventions: libapriltag reports corners with pixel `(x, y)` covering
//! `[x, x + 1) × [y, y + 1)` ([`GrayImage`]); OpenCV and `CameraIntrinsics` put the centre
//! of pixel `(x, y)` at `(x, y)`. So a corner in OpenCV's convention is `detected − ½`.
//!
//! The default takes libapriltag's corners as they are (`quad_decimate = 1`,
//! `refine_edges`), measured on the twin's images (every edge box-filtered exactly, PSF
//! σ 0.5 px, sensor noise, a lens with k1 = −0.12; `tests/integration/board_pose.rs`):
//! - They are **unbiased** there: the mean error is within ±0.02 px on both axes for a
//!   PSF from 0 to 1.5 px, RMS about 0.13 px. The 0.125 px that
//!   `tests/integration/board_detect.rs` pins is a property of *aliased* renders (each
//!   pixel the colour at its centre, edges exactly on pixel boundaries), where a step
//!   between two pixels does not say where in between the edge lies. Adding it back
//!   ([`DETECTOR_CORNER_BIAS_PX`]) moves every corner of a real image by 1/8 px and the
//!   board by ~0.06 mm at 0.5 m.
//! - The curvature a distorting lens gives a tag's edges (libapriltag fits straight lines
//!   to whole edges) does not show at these sizes: the pose errors stay a fifth of the
//!   bench's bounds.
//! - `cornerSubPix` in a window below one cell (so it sees only the corner's own two
//!   edges) uses fewer pixels than the line fit and is noisier: corner RMS about
//!   0.18 px, rotation RMS about 0.03° against 0.02°. It stays as an option, e.g. for
//!   blurrier or larger tags.

use crate::detector::Detection;
use crate::error::AprilTagError;
use crate::gray::GrayImage;
use crate::pose::TagObservation;
use opencv::core::{Mat, Point2f, Size, TermCriteria, Vector};
use opencv::imgproc;

/// libapriltag 3.3.0's corner bias on aliased renders (`quad_decimate = 1` or
/// `refine_edges`): corners come out this much too small on both axes. Not present on
/// images whose edges are anti-aliased, as a camera's are (see the module's notes).
pub const DETECTOR_CORNER_BIAS_PX: f64 = 0.125;

/// How detector corners become the corners the pose rests on.
#[derive(Debug, Clone, PartialEq)]
pub enum CornerRefinement {
    /// The detector's corners in OpenCV's convention, plus `bias_px` on both axes
    /// (0 for camera images; [`DETECTOR_CORNER_BIAS_PX`] for aliased renders).
    Detector { bias_px: f64 },
    /// The detector's corners, then `cv::cornerSubPix` on the grey image: a search window of half-side
    /// `window_cells` × the tag's smallest cell (pixels, from its detected sides), within
    /// `[2, max_half_window_px]`. Below one cell the window sees only the corner's two
    /// edges (the quiet ring outside, the black border inside).
    SubPix { window_cells: f64, max_half_window_px: u32 },
}

impl Default for CornerRefinement {
    fn default() -> Self {
        CornerRefinement::Detector { bias_px: 0.0 }
    }
}

impl CornerRefinement {
    pub(crate) fn validate(&self) -> Result<(), AprilTagError> {
        let bad = |field, reason| Err(AprilTagError::InvalidPoseConfig { field, reason });
        match *self {
            CornerRefinement::Detector { bias_px } => {
                if !(bias_px.is_finite() && bias_px.abs() < 1.0) {
                    return bad("bias_px", "must be finite and below 1 px");
                }
            }
            CornerRefinement::SubPix { window_cells, max_half_window_px } => {
                if !(window_cells.is_finite() && window_cells > 0.0 && window_cells <= 1.0) {
                    return bad("window_cells", "must be in (0, 1]");
                }
                if !(2..=64).contains(&max_half_window_px) {
                    return bad("max_half_window_px", "must be in 2..=64");
                }
            }
        }
        Ok(())
    }
}

/// Half-sides of the search window below this many pixels leave too few edge pixels:
/// such a tag keeps the detector's corners.
const MIN_HALF_WINDOW_PX: f64 = 2.0;

/// The detections as observations in OpenCV's convention, refined as asked.
/// `cells_per_side` is the black square's side in cells (8 for tag36h11).
pub fn tag_observations(
    detections: &[Detection],
    gray: &GrayImage,
    refinement: &CornerRefinement,
    cells_per_side: f64,
) -> Result<Vec<TagObservation>, AprilTagError> {
    refinement.validate()?;
    let shift = |bias_px: f64| {
        move |d: &Detection| TagObservation {
            id: d.id,
            corners_px: d.corners_px.map(|[x, y]| [x - 0.5 + bias_px, y - 0.5 + bias_px]),
        }
    };
    match *refinement {
        CornerRefinement::Detector { bias_px } => Ok(detections.iter().map(shift(bias_px)).collect()),
        CornerRefinement::SubPix { window_cells, max_half_window_px } => {
            let start: Vec<TagObservation> = detections.iter().map(shift(0.0)).collect();
            sub_pix(gray, start, window_cells, f64::from(max_half_window_px), cells_per_side)
        }
    }
}

fn sub_pix(gray: &GrayImage, mut tags: Vec<TagObservation>, window_cells: f64, max_half: f64, cells_per_side: f64) -> Result<Vec<TagObservation>, AprilTagError> {
    gray.validate()?;
    let rows = i32::try_from(gray.height).map_err(|_| AprilTagError::ImageTooLarge { width: gray.width, height: gray.height })?;
    let cols = i32::try_from(gray.width).map_err(|_| AprilTagError::ImageTooLarge { width: gray.width, height: gray.height })?;
    let image = Mat::new_rows_cols_with_data(rows, cols, &gray.pixels).map_err(AprilTagError::opencv("Mat::new_rows_cols_with_data"))?;
    let criteria = TermCriteria::new(opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS, 40, 1e-4)
        .map_err(AprilTagError::opencv("TermCriteria"))?;
    for tag in &mut tags {
        let c = &tag.corners_px;
        let side = |a: usize, b: usize| ((c[a][0] - c[b][0]).powi(2) + (c[a][1] - c[b][1]).powi(2)).sqrt();
        let shortest = [side(0, 1), side(1, 2), side(2, 3), side(3, 0)].into_iter().fold(f64::INFINITY, f64::min);
        let half = (window_cells * shortest / cells_per_side).floor().min(max_half);
        if half.is_nan() || half < MIN_HALF_WINDOW_PX {
            continue;
        }
        let mut points: Vector<Point2f> = c.iter().map(|p| Point2f::new(p[0] as f32, p[1] as f32)).collect();
        let win = Size::new(half as i32, half as i32);
        imgproc::corner_sub_pix(&image, &mut points, win, Size::new(-1, -1), criteria)
            .map_err(AprilTagError::opencv("cornerSubPix"))?;
        for (k, p) in points.iter().enumerate() {
            tag.corners_px[k] = [f64::from(p.x), f64::from(p.y)];
        }
    }
    Ok(tags)
}
