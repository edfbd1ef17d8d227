//! Dense per-pixel maps (flat fields, black level, the screen's 3-D points) live beside
//! the calibration TOML in EXR files, named in the TOML by relative path and sha256 so
//! the TOML's own hash pins them too. Samples are f32, row-major, top row first, one
//! sample per pixel centre (pixel `(x, y)` at integer coordinates, as in OpenCV).
//!
//! `save` names each file `<role>-<first 16 hex of its hash>.exr`: a name that follows
//! the content, so two calibrations in one folder never overwrite each other's maps.

use super::error::{Fault, Segment};
use crate::hash::ContentHash;
use crate::input_error::{InputError, InputErrorKind};
use serde::{Deserialize, Serialize};
use std::io::Cursor;
use std::path::{Component, Path};

/// The data of a map; empty until loaded or built.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MapImage {
    /// `(name, samples)`, in the order the map's role lists its channels.
    pub channels: Vec<(String, Vec<f32>)>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SidecarMap {
    /// Relative to the calibration file's folder; `save` sets it.
    pub path: String,
    /// `sha256:<hex>` of the file's bytes; `save` sets it, `load` checks it.
    pub sha256: String,
    /// The map's stated resolution; the EXR must match it.
    pub width_px: u32,
    pub height_px: u32,
    #[serde(skip)]
    pub image: MapImage,
}

impl SidecarMap {
    /// A map built in memory (the twin's truth, a measurement), not yet saved.
    pub fn new(width_px: u32, height_px: u32, channels: Vec<(String, Vec<f32>)>) -> SidecarMap {
        SidecarMap { path: String::new(), sha256: String::new(), width_px, height_px, image: MapImage { channels } }
    }

    pub fn pixel_count(&self) -> usize {
        self.width_px as usize * self.height_px as usize
    }

    /// Sample `channel` (an index into the role's channel list) at pixel `(x, y)`.
    pub fn sample(&self, channel: usize, x: u32, y: u32) -> Option<f32> {
        if x >= self.width_px || y >= self.height_px {
            return None;
        }
        let samples = &self.image.channels.get(channel)?.1;
        samples.get(y as usize * self.width_px as usize + x as usize).copied()
    }

    /// The in-memory image has exactly the role's channels at the stated resolution.
    pub fn validate(&self, channels: &[&str]) -> Result<(), Fault> {
        if self.width_px == 0 || self.height_px == 0 {
            return Err(Fault::invalid("width_px", "a map's resolution must be positive"));
        }
        // A map read from TOML has no data until its sidecar is loaded: nothing more to check.
        if self.image.channels.is_empty() {
            return Ok(());
        }
        let names: Vec<&str> = self.image.channels.iter().map(|(n, _)| n.as_str()).collect();
        if names != channels {
            return Err(Fault::invalid("path", format!("map has channels {names:?}; this map needs {channels:?}")));
        }
        for (name, samples) in &self.image.channels {
            if samples.len() != self.pixel_count() {
                return Err(Fault::invalid(
                    "width_px",
                    format!("channel {name} has {} samples; {} × {} needs {}", samples.len(), self.width_px, self.height_px, self.pixel_count()),
                ));
            }
        }
        Ok(())
    }

    /// The EXR bytes of the map (deterministic: ZIP, one thread, lines in order).
    pub fn encode(&self) -> Result<Vec<u8>, String> {
        use exr::prelude::*;
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = self
            .image
            .channels
            .iter()
            .map(|(name, samples)| AnyChannel::new(name.as_str(), FlatSamples::F32(samples.clone())))
            .collect();
        let encoding = Encoding { compression: Compression::ZIP16, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
        let size = (self.width_px as usize, self.height_px as usize);
        let layer = Layer::new(size, LayerAttributes::default(), encoding, AnyChannels::sort(list));
        let mut bytes = Vec::new();
        Image::from_layer(layer).write().non_parallel().to_buffered(Cursor::new(&mut bytes)).map_err(|e| e.to_string())?;
        Ok(bytes)
    }

    /// Read the file this map names, relative to `folder`: the path must stay inside the
    /// folder, the bytes must hash as stated, and the image must be the stated size with
    /// the role's channels. `file` names the TOML in errors.
    pub fn load_image(&mut self, folder: &Path, channels: &[&str], field: &[Segment], file: &str, text: &str) -> Result<(), InputError> {
        let fault = |kind, key: &str, reason: String| {
            let mut path = field.to_vec();
            path.push(Segment::Key(key.to_string()));
            Fault { kind, path, reason }.into_input_error(file, Some(text))
        };
        let rel = Path::new(&self.path);
        if self.path.is_empty() || !rel.components().all(|c| matches!(c, Component::Normal(_))) {
            return Err(fault(InputErrorKind::InvalidValue, "path", format!("`{}` must be a relative path inside the calibration's folder", self.path)));
        }
        let full = folder.join(rel);
        let bytes = std::fs::read(&full).map_err(|e| {
            let kind = if e.kind() == std::io::ErrorKind::NotFound { InputErrorKind::MissingFile } else { InputErrorKind::Io };
            fault(kind, "path", format!("sidecar {}: {e}", full.display()))
        })?;
        let actual = ContentHash::of(&bytes);
        if actual.0 != self.sha256 {
            return Err(fault(InputErrorKind::HashMismatch, "sha256", format!("sidecar {} hashes to {actual}, not {}", self.path, self.sha256)));
        }
        self.image = decode(&bytes, self.width_px, self.height_px, channels)
            .map_err(|reason| fault(InputErrorKind::InvalidValue, "path", format!("sidecar {}: {reason}", self.path)))?;
        Ok(())
    }
}

fn decode(bytes: &[u8], width_px: u32, height_px: u32, channels: &[&str]) -> Result<MapImage, String> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| format!("not a readable EXR: {e}"))?;
    let layer = image.layer_data;
    if layer.size.0 != width_px as usize || layer.size.1 != height_px as usize {
        return Err(format!("is {} × {} px; the calibration states {width_px} × {height_px}", layer.size.0, layer.size.1));
    }
    let mut out = Vec::new();
    for want in channels {
        let found = layer.channel_data.list.iter().find(|c| c.name.to_string() == *want).ok_or_else(|| format!("has no channel {want}"))?;
        out.push((want.to_string(), found.sample_data.values_as_f32().collect()));
    }
    if layer.channel_data.list.len() != channels.len() {
        return Err(format!("has {} channels; expected only {channels:?}", layer.channel_data.list.len()));
    }
    Ok(MapImage { channels: out })
}
