//! Drawing a board at an exact scale: for printing, and for the twin's renders.

use crate::bitmap::{tag_bitmap, TagBitmap, WHITE};
use crate::board::Board;
use crate::error::AprilTagError;
use crate::gray::GrayImage;

/// Renders larger than this many pixels are refused rather than allocated.
pub const MAX_RENDER_PIXELS: u64 = 1 << 28;

/// Where the board lands in a rendered image. A board point `(x, y)` (metres, board
/// frame) is at pixel coordinates `((x + margin_m) * px_per_m, (y + margin_m) * px_per_m)`
/// in the crate's pixel convention (pixel `(i, j)` covers `[i, i+1) × [j, j+1)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderScale {
    pub px_per_m: f64,
    /// White paper around the black squares, metres; at least one cell (the quiet ring).
    pub margin_m: f64,
}

impl RenderScale {
    /// A scale where every cell is exactly `px_per_cell` pixels and the margin is
    /// `margin_cells` cells: edges fall on pixel boundaries wherever the spacing is a
    /// whole number of cells.
    pub fn per_cell(
        board: &Board,
        px_per_cell: u32,
        margin_cells: u32,
    ) -> Result<Self, AprilTagError> {
        let cell_m = board.cell_size_m()?;
        Ok(Self {
            px_per_m: f64::from(px_per_cell) / cell_m,
            margin_m: f64::from(margin_cells) * cell_m,
        })
    }

    /// Pixel coordinates of a board point given in metres.
    pub fn to_px(&self, board_xy_m: [f64; 2]) -> [f64; 2] {
        board_xy_m.map(|v| (v + self.margin_m) * self.px_per_m)
    }
}

impl Board {
    /// Black tags on white, each pixel the colour at its centre (no anti-aliasing).
    pub fn render(&self, scale: &RenderScale) -> Result<GrayImage, AprilTagError> {
        self.validate()?;
        let cell_m = self.cell_size_m()?;
        let bad = |reason: String| Err(AprilTagError::InvalidRender { reason });
        if !(scale.px_per_m.is_finite() && scale.px_per_m > 0.0) {
            return bad(format!(
                "px_per_m = {} must be finite and > 0",
                scale.px_per_m
            ));
        }
        if !(scale.margin_m.is_finite() && scale.margin_m >= cell_m * (1.0 - 1e-9)) {
            return bad(format!(
                "margin_m = {} must be >= one cell ({cell_m} m)",
                scale.margin_m
            ));
        }
        let [w_m, h_m] = self.extent_m();
        let side_px = |len_m: f64| ((len_m + 2.0 * scale.margin_m) * scale.px_per_m).round();
        let (w, h) = (side_px(w_m), side_px(h_m));
        if !(w >= 1.0 && h >= 1.0 && w * h <= MAX_RENDER_PIXELS as f64) {
            return bad(format!(
                "a {w}x{h} px render is empty or larger than {MAX_RENDER_PIXELS} px"
            ));
        }
        let (w, h) = (w as u32, h as u32);
        let tags: Vec<TagBitmap> = self.tag_ids().map(tag_bitmap).collect::<Result<_, _>>()?;

        let mut img = GrayImage::filled(w, h, WHITE)?;
        // Each axis separately: which tag column/row and which cell a pixel centre is in.
        let cols: Vec<Option<(u32, u32)>> = (0..w)
            .map(|i| self.locate(i, scale, self.cols, cell_m))
            .collect();
        let rows: Vec<Option<(u32, u32)>> = (0..h)
            .map(|j| self.locate(j, scale, self.rows, cell_m))
            .collect();
        for (j, row) in rows.iter().enumerate() {
            let Some((tag_row, cy)) = *row else { continue };
            for (i, col) in cols.iter().enumerate() {
                let Some((tag_col, cx)) = *col else { continue };
                let tag = &tags[(tag_row * self.cols + tag_col) as usize];
                let border = tag.border_start_cell;
                let v = tag.cell(cx + border, cy + border).unwrap_or(WHITE);
                img.pixels[j * w as usize + i] = v;
            }
        }
        Ok(img)
    }

    /// For pixel index `i` along an axis with `n` tags: the tag index and the cell
    /// inside its black square (0..8) that the pixel centre falls in, if any.
    fn locate(&self, i: u32, scale: &RenderScale, n: u32, cell_m: f64) -> Option<(u32, u32)> {
        let v_m = (f64::from(i) + 0.5) / scale.px_per_m - scale.margin_m;
        if v_m < 0.0 {
            return None;
        }
        let k = (v_m / self.pitch_m()).floor();
        let local_m = v_m - k * self.pitch_m();
        if k >= f64::from(n) || local_m >= self.tag_size_m {
            return None;
        }
        let cells = (self.tag_size_m / cell_m).round() as u32;
        let cell = ((local_m / cell_m).floor() as u32).min(cells.saturating_sub(1));
        Some((k as u32, cell))
    }
}
