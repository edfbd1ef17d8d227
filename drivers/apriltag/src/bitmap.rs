//! Tag images as grids of black/white cells, rendered the way libapriltag's own
//! `apriltag_to_image` renders them (a test compares the two cell for cell).

use crate::error::AprilTagError;
use crate::family::{FamilyLayout, FAMILY_NAME};
use crate::gray::GrayImage;

pub const BLACK: u8 = 0;
pub const WHITE: u8 = 255;

/// One tag36h11 tag: `size_cells × size_cells` cells, row-major, each `BLACK` or
/// `WHITE`, including the one-cell white quiet ring. The black square the detector
/// finds (its corners are the detection corners) spans cells
/// `border_start_cell .. border_start_cell + width_at_border_cells` on both axes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TagBitmap {
    pub id: u32,
    /// `total_width` of the family: 10 for tag36h11.
    pub size_cells: u32,
    /// 1 for tag36h11.
    pub border_start_cell: u32,
    /// 8 for tag36h11.
    pub width_at_border_cells: u32,
    pub cells: Vec<u8>,
}

/// Renders tag36h11 code `id`.
pub fn tag_bitmap(id: u32) -> Result<TagBitmap, AprilTagError> {
    render_code(FamilyLayout::tag36h11()?, id)
}

/// Number of ids in tag36h11 (valid ids are `0..tag36h11_ncodes()`).
pub fn tag36h11_ncodes() -> Result<u32, AprilTagError> {
    Ok(FamilyLayout::tag36h11()?.codes.len() as u32)
}

pub(crate) fn render_code(fam: &FamilyLayout, id: u32) -> Result<TagBitmap, AprilTagError> {
    let code = *fam
        .codes
        .get(id as usize)
        .ok_or(AprilTagError::UnknownTagId {
            id,
            family: FAMILY_NAME,
            ncodes: fam.codes.len() as u32,
        })?;
    let n = fam.total_width as usize;
    // The image starts black; the loops below paint white, as apriltag_to_image does.
    let mut cells = vec![BLACK; n * n];

    // A one-cell white ring. For the classic layout (tag36h11) it is the outermost ring
    // (the quiet zone) and the black border lies just inside it; for reversed-border
    // layouts it lies at the border itself. Same arithmetic as the C code.
    let ring = fam.width_at_border as usize + if fam.reversed_border { 0 } else { 2 };
    let ring_start = (n - ring.min(n)) / 2;
    let ring_end = ring_start + ring.min(n) - 1;
    for i in ring_start..=ring_end {
        for (x, y) in [
            (i, ring_start),
            (i, ring_end),
            (ring_start, i),
            (ring_end, i),
        ] {
            cells[y * n + x] = WHITE;
        }
    }

    // Data bits: the most significant of `nbits` comes first.
    let border_start = (fam.total_width - fam.width_at_border) as usize / 2;
    for i in 0..fam.nbits as usize {
        if code >> (fam.nbits as usize - 1 - i) & 1 == 1 {
            let x = fam.bit_x[i] as usize + border_start;
            let y = fam.bit_y[i] as usize + border_start;
            cells[y * n + x] = WHITE;
        }
    }
    Ok(TagBitmap {
        id,
        size_cells: fam.total_width,
        border_start_cell: border_start as u32,
        width_at_border_cells: fam.width_at_border,
        cells,
    })
}

impl TagBitmap {
    /// The cell at column `x`, row `y`, or `None` outside the tag.
    pub fn cell(&self, x: u32, y: u32) -> Option<u8> {
        if x >= self.size_cells || y >= self.size_cells {
            return None;
        }
        self.cells.get((y * self.size_cells + x) as usize).copied()
    }

    /// The tag as an image, each cell a `px_per_cell`-sided square (quiet ring included).
    pub fn to_gray(&self, px_per_cell: u32) -> Result<GrayImage, AprilTagError> {
        let side = self
            .size_cells
            .checked_mul(px_per_cell)
            .filter(|&s| s > 0)
            .ok_or_else(|| AprilTagError::InvalidRender {
                reason: format!("px_per_cell {px_per_cell} gives no usable image"),
            })?;
        let mut img = GrayImage::filled(side, side, WHITE)?;
        for y in 0..side {
            for x in 0..side {
                let v = self.cell(x / px_per_cell, y / px_per_cell).unwrap_or(WHITE);
                img.pixels[(y * side + x) as usize] = v;
            }
        }
        Ok(img)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::Tag36h11;
    use crate::ffi;

    /// libapriltag's own rendering, copied out and freed.
    fn c_render(fam: &Tag36h11, id: u32) -> (u32, Vec<u8>) {
        // SAFETY: live family and an id below ncodes (the caller's loop bound).
        let im = unsafe { ffi::apriltag_to_image(fam.as_ptr(), id as i32) };
        assert!(!im.is_null());
        // SAFETY: `im` is a live image of width x height with `stride` bytes per row;
        // it is destroyed once, after the copy.
        unsafe {
            let i = &*im;
            assert_eq!(i.width, i.height);
            let n = i.width as usize;
            let mut out = Vec::with_capacity(n * n);
            for y in 0..n {
                out.extend_from_slice(std::slice::from_raw_parts(
                    i.buf.add(y * i.stride as usize),
                    n,
                ));
            }
            ffi::image_u8_destroy(im);
            (n as u32, out)
        }
    }

    #[test]
    fn every_tag36h11_code_matches_apriltag_to_image() {
        let fam = Tag36h11::create().unwrap();
        let n = tag36h11_ncodes().unwrap();
        assert_eq!(n, 587);
        for id in 0..n {
            let ours = tag_bitmap(id).unwrap();
            let (side, theirs) = c_render(&fam, id);
            assert_eq!(ours.size_cells, side, "id {id}");
            assert_eq!(ours.cells, theirs, "id {id}");
        }
    }

    #[test]
    fn classic_layout_has_white_ring_and_black_border() {
        let t = tag_bitmap(7).unwrap();
        assert_eq!(
            (t.size_cells, t.border_start_cell, t.width_at_border_cells),
            (10, 1, 8)
        );
        for i in 0..10 {
            for (x, y) in [(i, 0), (i, 9), (0, i), (9, i)] {
                assert_eq!(t.cell(x, y), Some(WHITE), "ring ({x},{y})");
            }
        }
        for i in 1..9 {
            for (x, y) in [(i, 1), (i, 8), (1, i), (8, i)] {
                assert_eq!(t.cell(x, y), Some(BLACK), "border ({x},{y})");
            }
        }
        assert_eq!(t.cell(10, 0), None);
    }

    #[test]
    fn unknown_id_is_a_typed_error() {
        assert!(matches!(
            tag_bitmap(587),
            Err(crate::AprilTagError::UnknownTagId {
                id: 587,
                ncodes: 587,
                ..
            })
        ));
    }
}
