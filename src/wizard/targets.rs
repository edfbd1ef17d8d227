//! Calibration targets to print: AprilTag boards as SVG at exact scale (the document's
//! size in millimetres, one user unit = 1 mm), so a print at 100 % gives the tag size
//! the calibration assumes. The wizard still tells the person to measure a printed tag.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vilcap_apriltag::{tag_bitmap, Board};

/// A board's SVG: black cells of every tag (rows of cells merged into one rectangle
/// each), white paper with a margin of `margin_m`, and a caption under it with the
/// tag size to check with a ruler.
pub fn board_svg(board: &Board, margin_m: f64, title: &str) -> Result<String, String> {
    board.validate().map_err(|e| e.to_string())?;
    let cell_m = board.cell_size_m().map_err(|e| e.to_string())?;
    let [w_m, h_m] = board.extent_m();
    let mm = |m: f64| m * 1000.0;
    let caption_mm = 12.0;
    let (width_mm, height_mm) = (mm(w_m + 2.0 * margin_m), mm(h_m + 2.0 * margin_m) + caption_mm);
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width_mm:.3}mm" height="{height_mm:.3}mm" viewBox="0 0 {width_mm:.3} {height_mm:.3}" shape-rendering="crispEdges">"#
    );
    let _ = writeln!(s, "<title>{title}</title>");
    let _ = writeln!(s, r#"<rect x="0" y="0" width="{width_mm:.3}" height="{height_mm:.3}" fill="white"/>"#);
    let _ = writeln!(s, r#"<g fill="black">"#);
    for id in board.tag_ids() {
        let (row, col) = board.tag_position(id).ok_or("tag off the board")?;
        let tag = tag_bitmap(id).map_err(|e| e.to_string())?;
        let cells = tag.width_at_border_cells;
        let x0 = margin_m + f64::from(col) * board.pitch_m();
        let y0 = margin_m + f64::from(row) * board.pitch_m();
        for cy in 0..cells {
            let mut cx = 0;
            while cx < cells {
                let black = |x: u32| tag.cell(x + tag.border_start_cell, cy + tag.border_start_cell) == Some(vilcap_apriltag::BLACK);
                if !black(cx) {
                    cx += 1;
                    continue;
                }
                let start = cx;
                while cx < cells && black(cx) {
                    cx += 1;
                }
                let _ = writeln!(
                    s,
                    r#"<rect x="{:.4}" y="{:.4}" width="{:.4}" height="{:.4}"/>"#,
                    mm(x0 + f64::from(start) * cell_m),
                    mm(y0 + f64::from(cy) * cell_m),
                    mm(f64::from(cx - start) * cell_m),
                    mm(cell_m)
                );
            }
        }
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        r#"<text x="{:.3}" y="{:.3}" font-family="sans-serif" font-size="4">{title}: tag36h11 ids {}-{}, tags {:.1} mm (black square), pitch {:.1} mm. Print at 100 %; measure a tag before use.</text>"#,
        mm(margin_m),
        height_mm - caption_mm / 2.0,
        board.first_id,
        board.tag_ids().end - 1,
        mm(board.tag_size_m),
        mm(board.pitch_m())
    );
    let _ = writeln!(s, "</svg>");
    Ok(s)
}

/// Write the boards the wizard's steps use into `dir`; the paths written.
pub fn write_targets(dir: &Path, boards: &[(&str, Board)]) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut out = Vec::new();
    for (name, board) in boards {
        let path = dir.join(format!("{name}.svg"));
        let svg = board_svg(board, 2.0 * board.cell_size_m().map_err(|e| e.to_string())?, name)?;
        std::fs::write(&path, svg).map_err(|e| format!("{}: {e}", path.display()))?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SVG's cells are the board's own render (the one the twin and the detector
    /// use), cell for cell, and its size is the board's in millimetres.
    #[test]
    fn svg_matches_the_boards_render_at_exact_scale() {
        let board = Board { rows: 2, cols: 3, tag_size_m: 0.04, tag_spacing_m: 0.01, first_id: 5 };
        let cell_m = board.cell_size_m().unwrap();
        let margin_m = 2.0 * cell_m;
        let svg = board_svg(&board, margin_m, "test").unwrap();
        let width_mm = (board.extent_m()[0] + 2.0 * margin_m) * 1000.0;
        assert!(svg.contains(&format!("width=\"{width_mm:.3}mm\"")), "{}", &svg[..300]);
        // Rasterise the rectangles at one pixel per cell and compare with the render.
        let scale = vilcap_apriltag::RenderScale::per_cell(&board, 1, 2).unwrap();
        let render = board.render(&scale).unwrap();
        let mut ours = vec![255u8; render.pixels.len()];
        let cell_mm = cell_m * 1000.0;
        for line in svg.lines().filter(|l| l.starts_with("<rect x") && !l.contains("white")) {
            let num = |k: &str| -> f64 {
                let i = line.find(&format!("{k}=\"")).unwrap() + k.len() + 2;
                line[i..].split('"').next().unwrap().parse().unwrap()
            };
            let (x, y, w) = ((num("x") / cell_mm).round() as usize, (num("y") / cell_mm).round() as usize, (num("width") / cell_mm).round() as usize);
            for i in x..x + w {
                ours[y * render.width as usize + i] = 0;
            }
        }
        assert_eq!(ours, render.pixels);
    }
}
