//! EXR files of any shape as an [`HdrImage`], for layouts other than lat-long (angular
//! maps, cube crosses). Same rules as exr_io.rs apart from the 2:1 shape: the first
//! valid layer at full resolution, channels R, G, B (A ignored; a lone Y read as grey),
//! any sample type and compression the exr crate decodes, and a data window equal to
//! the display window. Row 0 is the top (EXR's first line, increasing y).
//!
//! exr_io.rs's lat-long reader does the same plus the 2:1 check; it could be written
//! on top of this one (it is left as it is here, to keep its callers untouched).

use std::io::Cursor;
use std::path::Path;

use exr::prelude::{ReadChannels, ReadLayers};

use super::error::{ProbeError, ProbeResult};
use super::hdr_image::HdrImage;

fn exr_err(path: &Path, reason: impl Into<String>) -> ProbeError {
    ProbeError::Exr { path: path.to_path_buf(), reason: reason.into() }
}

/// Reads an EXR image of any shape; values are not checked.
pub fn read_exr_image(path: &Path) -> ProbeResult<HdrImage> {
    let bytes = std::fs::read(path).map_err(|e| exr_err(path, format!("cannot read: {e}")))?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| exr_err(path, format!("cannot decode EXR: {e}")))?;
    let layer = &image.layer_data;
    let (width, height) = (layer.size.0, layer.size.1);
    let display = image.attributes.display_window;
    if display.size.0 != width
        || display.size.1 != height
        || display.position != layer.attributes.layer_position
    {
        return Err(exr_err(
            path,
            format!(
                "data window {width}x{height} at {:?} is not the display window {}x{} at {:?}; \
                 a cropped probe image is not supported",
                layer.attributes.layer_position, display.size.0, display.size.1, display.position
            ),
        ));
    }
    let find = |name: &str| {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .map(|c| c.sample_data.values_as_f32().collect::<Vec<f32>>())
    };
    let planes = match (find("R"), find("G"), find("B"), find("Y")) {
        (Some(r), Some(g), Some(b), _) => [r, g, b],
        (None, None, None, Some(y)) => [y.clone(), y.clone(), y],
        _ => {
            let names: Vec<String> =
                layer.channel_data.list.iter().map(|c| c.name.to_string()).collect();
            return Err(exr_err(path, format!("needs channels R, G, B (or Y alone); found {names:?}")));
        }
    };
    let n = width * height;
    if planes.iter().any(|p| p.len() != n) {
        return Err(exr_err(path, "a channel has the wrong number of samples (subsampled?)"));
    }
    let rgb = (0..n).map(|i| [planes[0][i], planes[1][i], planes[2][i]]).collect();
    HdrImage::new(width, height, rgb).map_err(|e| exr_err(path, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_rgba_exr_from_the_exr_crate_is_read_top_row_first() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("square.exr");
        // Written by the exr crate directly: pixel (x, y) = (x, y, 7, alpha 0.5).
        exr::prelude::write_rgba_file(&path, 3, 3, |x, y| (x as f32, y as f32, 7.0, 0.5))
            .expect("exr writes it");
        let image = read_exr_image(&path).expect("read");
        assert_eq!((image.width(), image.height()), (3, 3));
        assert_eq!(image.pixel(0, 2), Some([2.0, 0.0, 7.0]));
        assert_eq!(image.pixel(2, 1), Some([1.0, 2.0, 7.0]));
    }

    #[test]
    fn garbage_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("garbage.exr");
        std::fs::write(&path, b"not an exr").expect("write");
        let message = read_exr_image(&path).expect_err("garbage").to_string();
        assert!(message.contains("garbage.exr") && message.contains("decode"), "{message}");
    }
}
