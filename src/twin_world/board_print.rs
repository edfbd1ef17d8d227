//! The tracking board's print as the near-field renderer draws it: `[world.board]`'s
//! tag36h11 grid (each tag's black square: its border and data cells from the family's
//! bitmap), black cells at `ink_fraction` on card at `paper_fraction`, the margin card.
//! The renderer places it exactly (vilcap-twin `TagGridPrint`).

use vilcap_apriltag::{tag_bitmap, BLACK};
use vilcap_scene::world::BoardSpec;
use vilcap_twin::rig::TagGridPrint;

pub fn board_print(spec: &BoardSpec) -> Result<TagGridPrint, String> {
    let mut ink_cells = Vec::new();
    let mut cells_per_side = 0;
    for k in 0..spec.tag_rows * spec.tag_cols {
        let tag = tag_bitmap(spec.first_tag_id + k).map_err(|e| e.to_string())?;
        cells_per_side = tag.width_at_border_cells;
        let b = tag.border_start_cell;
        ink_cells.push((0..cells_per_side * cells_per_side).map(|i| tag.cell(b + i % cells_per_side, b + i / cells_per_side) == Some(BLACK)).collect());
    }
    Ok(TagGridPrint {
        rows: spec.tag_rows,
        cols: spec.tag_cols,
        tag_size_m: spec.tag_size_m,
        tag_gap_m: spec.tag_gap_m,
        cells_per_side,
        ink_cells,
        paper_rel: spec.paper_fraction,
        ink_rel: spec.ink_fraction,
    })
}
