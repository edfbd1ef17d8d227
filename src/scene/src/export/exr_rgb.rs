//! An RGB image of any size as EXR (f32 R, G, B; ZIP), written through a temporary file
//! renamed into place. Row 0 is the image's top row. The probe has its own writer
//! (probe/exr_io.rs) because it must be 2:1 and checked against the convention.

use super::error::ExportError;
use exr::prelude::{AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, SmallVec, Text, WritableImage};
use std::io::Cursor;
use std::path::Path;

pub fn write_rgb_exr(path: &Path, width_px: usize, height_px: usize, rgb: &[[f32; 3]]) -> Result<Vec<u8>, ExportError> {
    let io = |reason: String| ExportError::Io { path: path.display().to_string(), reason };
    if width_px == 0 || height_px == 0 || rgb.len() != width_px * height_px {
        return Err(io(format!("{} texels for a {width_px}x{height_px} image", rgb.len())));
    }
    if let Some(v) = rgb.iter().flatten().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(io(format!("radiance {v} is not finite and ≥ 0")));
    }
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (ch, name) in ["R", "G", "B"].into_iter().enumerate() {
        list.push(AnyChannel::new(Text::from(name), FlatSamples::F32(rgb.iter().map(|t| t[ch]).collect())));
    }
    let layer = Layer::new((width_px, height_px), LayerAttributes::default(), Encoding::SMALL_LOSSLESS, AnyChannels::sort(list));
    let mut cursor = Cursor::new(Vec::new());
    Image::from_layer(layer).write().to_buffered(&mut cursor).map_err(|e| io(format!("cannot encode EXR: {e}")))?;
    let bytes = cursor.into_inner();
    write_atomic(path, &bytes)?;
    Ok(bytes)
}

pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    let io = |reason: String| ExportError::Io { path: path.display().to_string(), reason };
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".partial");
    let tmp = path.with_file_name(name);
    std::fs::write(&tmp, bytes).map_err(|e| io(e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(format!("cannot move the written file into place: {e}"))
    })
}
