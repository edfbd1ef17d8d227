//! `[world.board]`: the fiducial board the tracker sees, fixed in the board frame `B`.
//! A grid of `tag_rows × tag_cols` square tags of side `tag_size_m` with `tag_gap_m`
//! between them, in the board's own xy plane (tags face its +z), centred on its
//! origin; tag ids run row by row from `first_tag_id`, row 0 at the board's +y edge.
//! It is printed: white card (`paper_fraction`, also the margin) and black tag cells
//! (`ink_fraction`), both diffuse.
//! `position_m` and `rotation_xyz_deg` place that plane in `B` (frame.rs).

use super::frame::rotation_from_xyz_deg;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// Tags in the tag36h11 family (ids 0..=586).
pub const TAG36H11_COUNT: u32 = 587;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoardSpec {
    /// Only `tag36h11` (the tracker's family).
    pub tag_family: String,
    pub tag_rows: u32,
    pub tag_cols: u32,
    pub tag_size_m: f64,
    pub tag_gap_m: f64,
    pub first_tag_id: u32,
    pub position_m: [f64; 3],
    pub rotation_xyz_deg: [f64; 3],
    /// The white border around the tag grid, each side.
    pub margin_m: f64,
    /// The card's diffuse albedo (between the tags and in the margin).
    pub paper_fraction: f64,
    /// The tags' black cells' diffuse albedo (below `paper_fraction`).
    pub ink_fraction: f64,
}

impl Default for BoardSpec {
    fn default() -> Self {
        BoardSpec {
            tag_family: "tag36h11".into(),
            tag_rows: 4,
            tag_cols: 6,
            tag_size_m: 0.025,
            tag_gap_m: 0.006,
            first_tag_id: 0,
            position_m: [0.0, 0.0, 0.0],
            rotation_xyz_deg: [0.0; 3],
            margin_m: 0.01,
            paper_fraction: 0.85,
            ink_fraction: 0.05,
        }
    }
}

impl BoardSpec {
    /// The tag grid's width and height (the tags' black squares and the gaps between
    /// them), in its plane.
    pub fn grid_extent_m(&self) -> [f64; 2] {
        let extent = |count: u32| count as f64 * self.tag_size_m + count.saturating_sub(1) as f64 * self.tag_gap_m;
        [extent(self.tag_cols), extent(self.tag_rows)]
    }

    /// Half the board's width and height (tag grid plus margin), in its plane.
    pub fn half_extents_m(&self) -> [f64; 2] {
        self.grid_extent_m().map(|e| e / 2.0 + self.margin_m)
    }

    pub fn board_from_grid(&self) -> Isometry3<f64> {
        let [x, y, z] = self.position_m;
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_rotation_matrix(&rotation_from_xyz_deg(self.rotation_xyz_deg)),
        )
    }
}
