//! The frame code's cells as the present shader draws them (`CodeCells` in
//! shaders/present.wgsl): up to 32 rectangles of output pixels, each one drive value,
//! drawn over whatever the frame shows. The drive values are quantised here, as CPU
//! frames are (`quantize::level`), so a cell stores exactly its level.

use crate::quantize;
use vilcap_api::FrameCodeLayout;

/// As many cells as the shader's uniform holds (16 bits × 2).
pub const MAX_CODE_CELLS: usize = 32;

/// `count`, then 32 rects (x0, y0, x1, y1 as u32), then 32 drives (RGBA f32): the
/// WGSL uniform's layout, 16 + 32 × 16 + 32 × 16 bytes.
pub const UNIFORM_BYTES: usize = 16 + MAX_CODE_CELLS * 32;

/// The uniform's bytes for a frame code under `layout` (`None`: no cells drawn).
pub fn uniform_bytes(layout: Option<&FrameCodeLayout>, frame_code: Option<u64>) -> Vec<u8> {
    let mut bytes = vec![0u8; UNIFORM_BYTES];
    let (Some(layout), Some(code)) = (layout, frame_code) else { return bytes };
    let drives = layout.cell_drives(code);
    let count = layout.cells.len().min(MAX_CODE_CELLS);
    bytes[0..4].copy_from_slice(&(count as u32).to_le_bytes());
    for (i, (cell, drive)) in layout.cells.iter().zip(&drives).take(count).enumerate() {
        let rect = [cell.x, cell.y, cell.x + cell.width, cell.y + cell.height];
        for (k, v) in rect.iter().enumerate() {
            let at = 16 + i * 16 + k * 4;
            bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
        }
        let level = quantize::level(*drive) as f32 / 255.0;
        for k in 0..3 {
            let at = 16 + MAX_CODE_CELLS * 16 + i * 16 + k * 4;
            bytes[at..at + 4].copy_from_slice(&level.to_le_bytes());
        }
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_api::PixelRect;

    #[test]
    fn the_uniform_holds_each_cell_and_its_level() {
        let layout = FrameCodeLayout::new(2, PixelRect::row(4, [1, 2], [3, 4], [5, 0]), 1.0, (64, 8)).unwrap();
        let b = uniform_bytes(Some(&layout), Some(2));
        let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
        let f32_at = |i: usize| f32::from_le_bytes(b[i..i + 4].try_into().unwrap());
        assert_eq!(u32_at(0), 4);
        // Cell 1: x 6..9, y 2..6.
        assert_eq!([u32_at(32), u32_at(36), u32_at(40), u32_at(44)], [6, 2, 9, 6]);
        // Code 2 = bits 0, 1: bit 0 lights cell 1, bit 1 lights cell 2.
        let drive = |cell: usize| f32_at(16 + MAX_CODE_CELLS * 16 + cell * 16);
        assert_eq!([drive(0), drive(1), drive(2), drive(3)], [0.0, 1.0, 1.0, 0.0]);
        assert!(uniform_bytes(None, Some(2)).iter().all(|b| *b == 0));
        assert!(uniform_bytes(Some(&layout), None).iter().all(|b| *b == 0));
    }
}
