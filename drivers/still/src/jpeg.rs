//! JPEG, for plain uses only (a texture photo, a preview): its values are tone-mapped
//! 8-bit, not proportional to exposure, so a multiplexed sequence refuses it before
//! this is reached. Decoded with the `image` crate.

use crate::error::StillError;
use crate::raw::RawImage;
use std::path::Path;
use vilcap_api::PixelFormat;

pub(crate) const JPEG_NON_LINEAR: &str = "JPEG values are tone-mapped (a gamma curve, often a picture style) and \
     8-bit, not proportional to exposure; a multiplexed sequence solves a linear system across frames and would be \
     wrong. Shoot raw (DNG/TIFF), or load with StillUse::Plain where linearity does not matter";

pub(crate) fn is_jpeg(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0xFF, 0xD8, 0xFF])
}

pub(crate) fn decode_jpeg(path: &Path, bytes: &[u8]) -> Result<RawImage, StillError> {
    // A JPEG being written lacks its end-of-image marker; decoders often return a grey
    // bottom instead of an error, so check for it first (past any zero padding).
    let end = bytes.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    if !bytes[..end].ends_with(&[0xFF, 0xD9]) {
        return Err(StillError::Incomplete {
            path: path.into(),
            reason: format!("no JPEG end-of-image marker after {} bytes", bytes.len()),
            waited_secs: None,
        });
    }
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Jpeg)
        .map_err(|e| StillError::Undecodable { path: path.into(), field: "JPEG data".into(), reason: e.to_string() })?;
    let (width, height) = (img.width(), img.height());
    let (pixel_format, samples): (PixelFormat, Vec<u16>) = match img.color().channel_count() {
        1 => (PixelFormat::Mono8, img.into_luma8().into_raw().into_iter().map(u16::from).collect()),
        _ => (PixelFormat::Rgb16, img.into_rgb8().into_raw().into_iter().map(u16::from).collect()),
    };
    Ok(RawImage { width, height, pixel_format, bit_depth: 8, white_level: None, black_level: None, samples })
}
