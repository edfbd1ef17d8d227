//! PNG previews of a pose's result, for a person to look at (never read back: the EXR
//! is the record). Linear values are scaled so the 99th percentile of valid pixels is
//! white, then gamma-encoded for display; invalid pixels are drawn red.

use super::error::{RecordsError, RecordsResult};
use super::storage::{write_atomic, Storage};
use std::path::Path;

pub fn write_preview_png(storage: &dyn Storage, path: &Path, width: u32, height: u32, value: &[f32], valid: &[f32]) -> RecordsResult<()> {
    let mut lit: Vec<f32> = value.iter().zip(valid).filter(|(v, ok)| **ok > 0.0 && v.is_finite() && **v > 0.0).map(|(v, _)| *v).collect();
    lit.sort_by(|a, b| a.total_cmp(b));
    let at = (lit.len().saturating_sub(1) as f64 * 0.99).round() as usize;
    let white = lit.get(at).copied().unwrap_or(1.0).max(f32::MIN_POSITIVE);
    let mut img = image::RgbImage::new(width, height);
    for (i, px) in img.pixels_mut().enumerate() {
        *px = if valid.get(i).copied().unwrap_or(0.0) > 0.0 {
            let v = (value.get(i).copied().unwrap_or(0.0) / white).clamp(0.0, 1.0).powf(1.0 / 2.2);
            let g = (v * 255.0).round() as u8;
            image::Rgb([g, g, g])
        } else {
            image::Rgb([255, 0, 0])
        };
    }
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png)
        .map_err(|e| RecordsError::Exr { path: path.to_path_buf(), reason: format!("encoding the PNG preview: {e}") })?;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| RecordsError::io(dir, "create previews folder", e))?;
    }
    write_atomic(storage, path, &bytes.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::RealStorage;

    #[test]
    fn a_preview_is_a_png_of_the_result_with_invalid_pixels_red() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("previews").join("p.png");
        let value = [0.0, 50.0, 100.0, 7.0];
        let valid = [1.0, 1.0, 1.0, 0.0];
        write_preview_png(&RealStorage, &path, 2, 2, &value, &valid).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.get_pixel(0, 0).0, [0, 0, 0]);
        assert_eq!(img.get_pixel(0, 1).0, [255, 255, 255], "the brightest valid pixel is white");
        let mid = img.get_pixel(1, 0).0[0];
        assert!(mid > 128 && mid < 255, "half the white level, gamma-encoded: {mid}");
        assert_eq!(img.get_pixel(1, 1).0, [255, 0, 0], "invalid pixels are red");
    }
}
