//! A planar board of tag36h11 tags in a grid: its description and 3-D geometry.
//!
//! Board frame: origin at the outer top-left corner of the black square of tag
//! `first_id` (row 0, column 0, as printed and seen from the front); x along a row
//! (right), y down the columns (down), z = x × y, pointing into the board, away from
//! someone looking at the printed face. All points of the board have z = 0.
//! Ids run row-major: the tag in row `r`, column `c` has id `first_id + r * cols + c`.
//!
//! Tag frame (for [`Board::board_from_tag`]): origin at the tag's centre, axes parallel
//! to the board's.

use crate::bitmap::tag36h11_ncodes;
use crate::error::AprilTagError;
use crate::family::FamilyLayout;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Board {
    pub rows: u32,
    pub cols: u32,
    /// Side of each tag's black square (the square whose corners are detected), metres.
    /// The white quiet ring outside it is not included.
    pub tag_size_m: f64,
    /// Gap between the black squares of neighbouring tags, metres. At least two cells
    /// (`2 * tag_size_m / 8`), so that neither tag's white ring is covered.
    pub tag_spacing_m: f64,
    pub first_id: u32,
}

impl Board {
    /// Checks sizes, spacing and that every id exists in tag36h11.
    pub fn validate(&self) -> Result<(), AprilTagError> {
        let bad = |reason: String| Err(AprilTagError::InvalidBoard { reason });
        if self.rows == 0 || self.cols == 0 {
            return bad(format!(
                "{} rows x {} cols has no tags",
                self.rows, self.cols
            ));
        }
        if !(self.tag_size_m.is_finite() && self.tag_size_m > 0.0) {
            return bad(format!(
                "tag_size_m = {} must be finite and > 0",
                self.tag_size_m
            ));
        }
        let min_gap_m = 2.0 * self.cell_size_m()?;
        // A relative tolerance, so a gap of exactly two cells written in decimal passes.
        if !(self.tag_spacing_m.is_finite() && self.tag_spacing_m >= min_gap_m * (1.0 - 1e-9)) {
            return bad(format!(
                "tag_spacing_m = {} must be >= {min_gap_m} (two cells: both tags' white rings)",
                self.tag_spacing_m
            ));
        }
        let ncodes = tag36h11_ncodes()?;
        let last = u64::from(self.first_id) + u64::from(self.rows) * u64::from(self.cols);
        if last > u64::from(ncodes) {
            return bad(format!(
                "ids {}..{last} exceed tag36h11's {ncodes} codes",
                self.first_id
            ));
        }
        Ok(())
    }

    pub fn tag_count(&self) -> u32 {
        self.rows.saturating_mul(self.cols)
    }

    /// The ids on the board, row-major.
    pub fn tag_ids(&self) -> std::ops::Range<u32> {
        self.first_id..self.first_id.saturating_add(self.tag_count())
    }

    /// `(row, col)` of tag `id`, or `None` if it is not on this board.
    pub fn tag_position(&self, id: u32) -> Option<(u32, u32)> {
        let k = id.checked_sub(self.first_id)?;
        (k < self.tag_count()).then(|| (k / self.cols, k % self.cols))
    }

    /// Side of one bit cell, metres (`tag_size_m / 8` for tag36h11).
    pub fn cell_size_m(&self) -> Result<f64, AprilTagError> {
        Ok(self.tag_size_m / f64::from(FamilyLayout::tag36h11()?.width_at_border))
    }

    /// Distance between the origins of neighbouring tags, metres.
    pub fn pitch_m(&self) -> f64 {
        self.tag_size_m + self.tag_spacing_m
    }

    /// Width (x) and height (y) of the region the black squares cover, metres.
    pub fn extent_m(&self) -> [f64; 2] {
        let span = |n: u32| f64::from(n) * self.pitch_m() - self.tag_spacing_m;
        [span(self.cols), span(self.rows)]
    }

    /// Centre of tag `id` in the board frame, metres.
    pub fn tag_center_m(&self, id: u32) -> Result<Point3<f64>, AprilTagError> {
        let (row, col) = self.tag_position(id).ok_or_else(|| self.not_on_board(id))?;
        let half = self.tag_size_m / 2.0;
        Ok(Point3::new(
            f64::from(col) * self.pitch_m() + half,
            f64::from(row) * self.pitch_m() + half,
            0.0,
        ))
    }

    /// The pose of tag `id`'s frame in the board frame (a pure translation).
    pub fn board_from_tag(&self, id: u32) -> Result<Isometry3<f64>, AprilTagError> {
        let c = self.tag_center_m(id)?;
        Ok(Isometry3::from_parts(
            Translation3::new(c.x, c.y, c.z),
            UnitQuaternion::identity(),
        ))
    }

    /// The four outer corners of tag `id`'s black square in the board frame, metres,
    /// in the order libapriltag reports `Detection::corners_px`: (-h, +h), (+h, +h),
    /// (+h, -h), (-h, -h) in the tag frame, h = tag_size_m / 2.
    pub fn tag_corners_m(&self, id: u32) -> Result<[Point3<f64>; 4], AprilTagError> {
        let pose = self.board_from_tag(id)?;
        let h = self.tag_size_m / 2.0;
        Ok(TAG_CORNER_SIGNS.map(|[sx, sy]| pose * Point3::new(sx * h, sy * h, 0.0)))
    }

    fn not_on_board(&self, id: u32) -> AprilTagError {
        AprilTagError::InvalidBoard {
            reason: format!("tag {id} is not on this board (ids {:?})", self.tag_ids()),
        }
    }
}

/// Corner directions in the tag frame, in libapriltag's detection order.
const TAG_CORNER_SIGNS: [[f64; 2]; 4] = [[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]];
