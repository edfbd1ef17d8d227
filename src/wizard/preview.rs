//! The wizard's preview of what the camera saw: a thumbnail in the terminal (characters
//! by brightness, so it works over ssh on any terminal) and the frame as a PNG beside
//! the calibration, for a closer look.

use super::step::Preview;
use std::path::{Path, PathBuf};

/// Darkest to brightest.
const RAMP: &[u8] = b" .:-=+*#%@";

/// The preview as `columns` characters a row; rows are taken twice as tall as columns
/// are wide (a terminal cell's shape). Each character is the mean of its block.
pub fn ascii_thumbnail(p: &Preview, columns: usize) -> String {
    let (w, h) = (p.width_px as usize, p.height_px as usize);
    if w == 0 || h == 0 || p.grey.len() != w * h || columns == 0 {
        return String::new();
    }
    let columns = columns.min(w);
    let block_w = w as f64 / columns as f64;
    let rows = ((h as f64 / (2.0 * block_w)).round() as usize).clamp(1, h);
    let block_h = h as f64 / rows as f64;
    let mut out = String::with_capacity((columns + 1) * rows);
    for r in 0..rows {
        let (y0, y1) = ((r as f64 * block_h) as usize, (((r + 1) as f64 * block_h) as usize).clamp(1, h));
        for c in 0..columns {
            let (x0, x1) = ((c as f64 * block_w) as usize, (((c + 1) as f64 * block_w) as usize).clamp(1, w));
            let (mut sum, mut n) = (0.0f64, 0usize);
            for y in y0..y1.max(y0 + 1) {
                for x in x0..x1.max(x0 + 1) {
                    let v = p.grey[y * w + x];
                    if v.is_finite() {
                        sum += f64::from(v.clamp(0.0, 1.0));
                        n += 1;
                    }
                }
            }
            let v = if n > 0 { sum / n as f64 } else { 0.0 };
            let i = ((v * (RAMP.len() - 1) as f64).round() as usize).min(RAMP.len() - 1);
            out.push(RAMP[i] as char);
        }
        out.push('\n');
    }
    out
}

/// Write the preview as an 8-bit grey PNG at `dir/<name>.png`.
pub fn write_png(p: &Preview, dir: &Path, name: &str) -> Result<PathBuf, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let bytes: Vec<u8> = p.grey.iter().map(|v| if v.is_finite() { (v.clamp(0.0, 1.0) * 255.0).round() as u8 } else { 0 }).collect();
    let img = image::GrayImage::from_raw(p.width_px, p.height_px, bytes).ok_or_else(|| format!("preview `{name}`: {} values for {} x {} px", p.grey.len(), p.width_px, p.height_px))?;
    let path = dir.join(format!("{name}.png"));
    img.save(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thumbnail_follows_brightness_and_keeps_the_shape() {
        // Left half black, right half white, 40 x 20 px.
        let grey = (0..40 * 20).map(|i| if i % 40 < 20 { 0.0 } else { 1.0 }).collect();
        let p = Preview { width_px: 40, height_px: 20, grey, caption: String::new() };
        let t = ascii_thumbnail(&p, 10);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 3, "{t}");
        for l in lines {
            assert_eq!(l, "     @@@@@");
        }
    }

    #[test]
    fn png_is_written_at_the_frames_size() {
        let dir = tempfile::tempdir().unwrap();
        let p = Preview { width_px: 4, height_px: 2, grey: vec![0.0, 0.5, 1.0, 2.0, f32::NAN, 0.1, 0.2, 0.3], caption: String::new() };
        let path = write_png(&p, dir.path(), "x").unwrap();
        let img = image::open(&path).unwrap().to_luma8();
        assert_eq!((img.width(), img.height()), (4, 2));
        assert_eq!(img.get_pixel(2, 0).0[0], 255);
        assert_eq!(img.get_pixel(1, 0).0[0], 128);
        assert_eq!(img.get_pixel(0, 1).0[0], 0);
    }
}
