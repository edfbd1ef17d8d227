//! Lat-long probes as EXR files.
//!
//! Reading: the first valid layer at full resolution; channels `R`, `G`, `B` (an `A`
//! channel is ignored; a lone `Y` channel is read as grey), any sample type the exr
//! crate decodes (half, float, uint) and any compression it reads (ZIP, PIZ, DWAA/DWAB,
//! …). Row 0 of the file is the zenith (convention.rs). Refused, with an error naming
//! the file: non-2:1 images (a lat-long probe is 2:1; resampling another shape would
//! guess a convention), a data window that is not the display window (the texels would
//! not be where the convention says), and — unless the caller asks for sanitizing —
//! NaN, infinite or negative texels.
//!
//! Writing: R, G, B as f32 (bit for bit on read-back) or f16, ZIP-compressed, through a
//! temporary file renamed into place so that a crash never leaves half a probe.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use exr::prelude::{
    f16, AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes,
    ReadChannels, ReadLayers, SmallVec, Text, WritableImage,
};

use super::error::{ProbeError, ProbeResult};
use super::latlong::LatLongProbe;
use super::texel_check::TexelReport;

/// The sample type written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExrPrecision {
    #[default]
    F32,
    /// Half floats: a quarter of the size; values above 65504 become infinite, so
    /// writing refuses them.
    F16,
}

fn exr_err(path: &Path, reason: impl Into<String>) -> ProbeError {
    ProbeError::Exr { path: path.to_path_buf(), reason: reason.into() }
}

/// Reads a probe, refusing NaN, infinite and negative texels.
pub fn read_probe_exr(path: &Path) -> ProbeResult<LatLongProbe> {
    let probe = read_unchecked(path)?;
    probe.validate(&path.display().to_string())?;
    Ok(probe)
}

/// Reads a probe and replaces NaN, infinite and negative texels by 0; the report says
/// how many and where, and must be shown to the user.
pub fn read_probe_exr_sanitized(path: &Path) -> ProbeResult<(LatLongProbe, TexelReport)> {
    let mut probe = read_unchecked(path)?;
    let report = probe.sanitize();
    Ok((probe, report))
}

fn read_unchecked(path: &Path) -> ProbeResult<LatLongProbe> {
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
                 a cropped lat-long probe is not supported",
                layer.attributes.layer_position, display.size.0, display.size.1, display.position
            ),
        ));
    }
    if width != 2 * height {
        return Err(exr_err(
            path,
            format!("image is {width}x{height}; a lat-long probe must be 2:1 (width = 2 x height)"),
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
            return Err(exr_err(
                path,
                format!("needs channels R, G, B (or Y alone); found {names:?}"),
            ));
        }
    };
    let n = width * height;
    if planes.iter().any(|p| p.len() != n) {
        return Err(exr_err(path, "a channel has the wrong number of samples (subsampled?)"));
    }
    let rgb = (0..n).map(|i| [planes[0][i], planes[1][i], planes[2][i]]).collect();
    LatLongProbe::new(width, height, rgb).map_err(|e| exr_err(path, e.to_string()))
}

/// Writes a probe (R, G, B; ZIP). Refuses probes with bad texels: a file that other
/// tools read must not carry a NaN either.
pub fn write_probe_exr(path: &Path, probe: &LatLongProbe, precision: ExrPrecision) -> ProbeResult<()> {
    probe.validate(&path.display().to_string())?;
    let plane = |ch: usize| probe.rgb().iter().map(|t| t[ch]).collect::<Vec<f32>>();
    let samples = |values: Vec<f32>| -> ProbeResult<FlatSamples> {
        Ok(match precision {
            ExrPrecision::F32 => FlatSamples::F32(values),
            ExrPrecision::F16 => {
                if let Some(v) = values.iter().find(|v| **v > f16::MAX.to_f32()) {
                    return Err(exr_err(path, format!("value {v} does not fit a half float")));
                }
                FlatSamples::F16(values.into_iter().map(f16::from_f32).collect())
            }
        })
    };
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (ch, name) in ["R", "G", "B"].into_iter().enumerate() {
        list.push(AnyChannel::new(Text::from(name), samples(plane(ch))?));
    }
    let layer = Layer::new(
        (probe.width(), probe.height()),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    let mut cursor = Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut cursor)
        .map_err(|e| exr_err(path, format!("cannot encode EXR: {e}")))?;
    let tmp = temp_path(path);
    std::fs::write(&tmp, cursor.into_inner())
        .map_err(|e| exr_err(path, format!("cannot write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        exr_err(path, format!("cannot move the written file into place: {e}"))
    })
}

fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".partial");
    path.with_file_name(name)
}
