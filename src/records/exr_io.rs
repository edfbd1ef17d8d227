//! EXR files of a run: raw frames and per-pose results, written losslessly.
//!
//! File format (`vilcap_format_version` = 1), one scan-line layer, ZIP16 compression:
//! - Raw frame (`vilcap_kind` = "frame"): one f32 channel per sample component, `Y`
//!   for mono and Bayer formats (the mosaic as delivered, not demosaiced) and `R`,
//!   `G`, `B` for rgb16. Every u16 is exactly representable in f32, so the file
//!   holds the sensor counts bit for bit. One text attribute `vilcap` (JSON) holds: `vilcap_format_version`
//!   (int), `vilcap_kind`, `camera`, `pixel_format` (text), `exposure_secs`,
//!   `gain_db`, `pedestal_counts` (double), `bit_depth` (int), `exposure_start_nanos`
//!   (text, because it is a u64; the run's clock). The camera's own frame counter is
//!   not in the file: it restarts with every session, and a resumed run's files must
//!   equal an uninterrupted run's bit for bit (the journal keeps it, as a timestamp).
//! - Pose result (`vilcap_kind` = "pose-result"): f32 channels `H` (counts per
//!   second), `valid` (1 or 0) and `variance`.
//!
//! Files are encoded in memory and written with `write_atomic`, so a crash never
//! leaves a half-written EXR under its final name.

use super::error::{IoContext, RecordsError, RecordsResult};
use super::storage::{write_atomic, Storage};
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Image, Layer, LayerAttributes,
    ReadChannels, ReadLayers, SmallVec, Text, WritableImage,
};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;
use vilcap_api::{Frame, PixelFormat};

pub const EXR_FORMAT_VERSION: i32 = 1;

/// sha256 hex of the samples as little-endian u16 bytes (the journaled checksum).
pub fn samples_sha256(samples: &[u16]) -> String {
    let mut hasher = Sha256::new();
    for sample in samples {
        hasher.update(sample.to_le_bytes());
    }
    hex::encode(hasher.finalize())
}

/// sha256 hex of the values as little-endian f32 bytes.
pub fn f32_sha256(values: &[f32]) -> String {
    planes_sha256(&[values])
}

/// sha256 of several f32 planes, one after another, little-endian.
pub fn planes_sha256(planes: &[&[f32]]) -> String {
    let mut hasher = Sha256::new();
    for plane in planes {
        for value in *plane {
            hasher.update(value.to_le_bytes());
        }
    }
    hex::encode(hasher.finalize())
}

fn exr_error(path: &Path, reason: impl Into<String>) -> RecordsError {
    RecordsError::Exr {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn text(path: &Path, value: &str) -> RecordsResult<Text> {
    Text::new_or_none(value)
        .ok_or_else(|| exr_error(path, format!("{value:?} cannot be stored as EXR text")))
}

fn channel_names(format: PixelFormat) -> &'static [&'static str] {
    match format {
        PixelFormat::Mono8 | PixelFormat::Mono16 | PixelFormat::BayerRggb16 => &["Y"],
        PixelFormat::Rgb16 => &["R", "G", "B"],
    }
}

/// Encode one layer of equally sized f32 channels and write it atomically.
fn write_layer(
    storage: &dyn Storage,
    path: &Path,
    width: u32,
    height: u32,
    attributes: LayerAttributes,
    channels: Vec<(&str, Vec<f32>)>,
) -> RecordsResult<()> {
    if width == 0 || height == 0 {
        return Err(exr_error(
            path,
            format!("image is {width}x{height}; EXR needs pixels"),
        ));
    }
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (name, values) in channels {
        list.push(AnyChannel::new(text(path, name)?, FlatSamples::F32(values)));
    }
    let layer = Layer::new(
        (width as usize, height as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    let mut cursor = Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut cursor)
        .map_err(|e| exr_error(path, format!("cannot encode: {e}")))?;
    write_atomic(storage, path, &cursor.into_inner())
}

/// Layer attributes with vilcap's metadata in one text attribute `vilcap` (JSON, keys
/// sorted). One attribute, because the exr crate keeps custom attributes in a hash map
/// whose order changes from process to process: several would make two runs of the
/// same plan write different bytes.
fn layer_attributes(path: &Path, kind: &str, mut meta: BTreeMap<String, String>) -> RecordsResult<LayerAttributes> {
    let mut attributes = LayerAttributes::named(text(path, kind)?);
    meta.insert("vilcap_format_version".into(), EXR_FORMAT_VERSION.to_string());
    meta.insert("vilcap_kind".into(), kind.to_string());
    let json = serde_json::to_string(&meta).map_err(|e| exr_error(path, e.to_string()))?;
    attributes.other.insert(text(path, "vilcap")?, AttributeValue::Text(text(path, &json)?));
    Ok(attributes)
}

/// Write a raw frame losslessly; returns `samples_sha256` of its samples.
pub fn write_frame_exr(storage: &dyn Storage, path: &Path, frame: &Frame) -> RecordsResult<String> {
    let meta = &frame.meta;
    let names = channel_names(meta.pixel_format);
    let pixels = meta.width as usize * meta.height as usize;
    if frame.samples.len() != pixels * names.len() {
        return Err(exr_error(
            path,
            format!(
                "frame has {} samples, {}x{} {} needs {}",
                frame.samples.len(),
                meta.width,
                meta.height,
                meta.pixel_format.name(),
                pixels * names.len()
            ),
        ));
    }
    // Interleaved samples → one plane per component.
    let channels = names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let plane = frame
                .samples
                .iter()
                .skip(c)
                .step_by(names.len())
                .map(|&s| f32::from(s))
                .collect();
            (*name, plane)
        })
        .collect();

    let fields: BTreeMap<String, String> = [
        ("camera", meta.camera.clone()),
        ("pixel_format", meta.pixel_format.name().to_string()),
        ("exposure_secs", meta.exposure_secs.to_string()),
        ("gain_db", meta.gain_db.to_string()),
        ("pedestal_counts", meta.pedestal_counts.to_string()),
        ("bit_depth", meta.bit_depth.to_string()),
        ("exposure_start_nanos", meta.exposure_start.nanos.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let attributes = layer_attributes(path, "frame", fields)?;

    write_layer(storage, path, meta.width, meta.height, attributes, channels)?;
    Ok(samples_sha256(&frame.samples))
}

/// Write a pose's result; returns `planes_sha256` of `H`, `valid` and `variance`.
pub fn write_pose_result_exr(
    storage: &dyn Storage,
    path: &Path,
    width: u32,
    height: u32,
    value: &[f32],
    valid: &[f32],
    variance: &[f32],
) -> RecordsResult<String> {
    let pixels = width as usize * height as usize;
    for (name, plane) in [("H", value), ("valid", valid), ("variance", variance)] {
        if plane.len() != pixels {
            return Err(exr_error(
                path,
                format!(
                    "channel {name} has {} values, {width}x{height} needs {pixels}",
                    plane.len()
                ),
            ));
        }
    }
    let attributes = layer_attributes(path, "pose-result", BTreeMap::new())?;
    let channels = vec![
        ("H", value.to_vec()),
        ("valid", valid.to_vec()),
        ("variance", variance.to_vec()),
    ];
    write_layer(storage, path, width, height, attributes, channels)?;
    // Every channel counts: a change in the mask or the variance is a change of the result.
    Ok(planes_sha256(&[value, valid, variance]))
}

/// An EXR file's first layer, as f32 planes, with its custom attributes rendered
/// as text (for tests, the report, and checking `vilcap_format_version`).
#[derive(Debug, Clone, PartialEq)]
pub struct ExrImage {
    pub width: u32,
    pub height: u32,
    /// Sorted by name, as EXR stores them.
    pub channels: Vec<(String, Vec<f32>)>,
    pub attributes: BTreeMap<String, String>,
}

impl ExrImage {
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        self.channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}

fn render_attribute(value: &AttributeValue) -> String {
    match value {
        AttributeValue::Text(t) => t.to_string(),
        AttributeValue::I32(v) => v.to_string(),
        AttributeValue::F32(v) => v.to_string(),
        AttributeValue::F64(v) => v.to_string(),
        other => format!("{other:?}"),
    }
}

pub fn read_exr_channels(path: &Path) -> RecordsResult<ExrImage> {
    let bytes = std::fs::read(path).ctx(path, "read EXR")?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| exr_error(path, format!("cannot decode: {e}")))?;
    let layer = &image.layer_data;
    let size = layer.size;
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    let mut attributes = BTreeMap::new();
    for (k, v) in &layer.attributes.other {
        let value = render_attribute(v);
        if k.to_string().as_str() == "vilcap" {
            let meta: BTreeMap<String, String> = serde_json::from_str(&value)
                .map_err(|e| exr_error(path, format!("attribute `vilcap` is not vilcap metadata: {e}")))?;
            attributes.extend(meta);
        } else {
            attributes.insert(k.to_string(), value);
        }
    }
    Ok(ExrImage {
        width: u32::try_from(size.0).map_err(|_| exr_error(path, "width too large"))?,
        height: u32::try_from(size.1).map_err(|_| exr_error(path, "height too large"))?,
        channels,
        attributes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::storage::RealStorage;
    use vilcap_api::{ClockTime, FrameMeta};

    fn frame(format: PixelFormat, width: u32, height: u32) -> Frame {
        let n = width as usize * height as usize * format.channels();
        // Cover the whole u16 range, including the extremes.
        let samples = (0..n)
            .map(|i| match i {
                0 => 0,
                1 => u16::MAX,
                _ => (i as u32).wrapping_mul(40_503) as u16,
            })
            .collect();
        Frame {
            meta: FrameMeta {
                camera: "cam0".into(),
                sequence_number: u64::MAX - 1,
                exposure_secs: 0.0125,
                gain_db: 3.5,
                pixel_format: format,
                bit_depth: 16,
                pedestal_counts: 64.0,
                exposure_start: ClockTime { nanos: 1 },
                device_timestamp_secs: None,
                received: ClockTime { nanos: 2 },
                width,
                height,
            },
            samples,
        }
    }

    #[test]
    fn mono_frame_round_trips_bit_for_bit() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("cam0-p01.exr");
        let frame = frame(PixelFormat::BayerRggb16, 37, 21);
        let sha = write_frame_exr(&RealStorage, &path, &frame).expect("write");
        assert_eq!(sha, samples_sha256(&frame.samples));

        let image = read_exr_channels(&path).expect("read");
        assert_eq!((image.width, image.height), (37, 21));
        assert_eq!(image.channels.len(), 1);
        let y = image.channel("Y").expect("Y channel");
        let back: Vec<u16> = y.iter().map(|&v| v as u16).collect();
        assert_eq!(back, frame.samples);
        assert_eq!(samples_sha256(&back), sha);
        assert_eq!(
            image
                .attributes
                .get("vilcap_format_version")
                .map(String::as_str),
            Some("1")
        );
        assert_eq!(
            image.attributes.get("camera").map(String::as_str),
            Some("cam0")
        );
        assert_eq!(
            image.attributes.get("pixel_format").map(String::as_str),
            Some("bayer-rggb16")
        );
        assert_eq!(
            image.attributes.get("gain_db").map(String::as_str),
            Some("3.5")
        );
        assert_eq!(
            image.attributes.get("exposure_start_nanos").map(String::as_str),
            Some(frame.meta.exposure_start.nanos.to_string().as_str())
        );
    }

    #[test]
    fn rgb_frame_round_trips_bit_for_bit() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("rgb.exr");
        let frame = frame(PixelFormat::Rgb16, 5, 4);
        write_frame_exr(&RealStorage, &path, &frame).expect("write");
        let image = read_exr_channels(&path).expect("read");
        let (r, g, b) = (
            image.channel("R").expect("R"),
            image.channel("G").expect("G"),
            image.channel("B").expect("B"),
        );
        let back: Vec<u16> = (0..20)
            .flat_map(|i| [r[i] as u16, g[i] as u16, b[i] as u16])
            .collect();
        assert_eq!(back, frame.samples);
    }

    #[test]
    fn frame_with_wrong_sample_count_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("bad.exr");
        let mut frame = frame(PixelFormat::Mono16, 4, 4);
        frame.samples.pop();
        let err = write_frame_exr(&RealStorage, &path, &frame).expect_err("must fail");
        assert!(matches!(err, RecordsError::Exr { .. }), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn pose_result_round_trips() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("pose-0000-cam0.exr");
        let (w, h) = (3u32, 2u32);
        let value = vec![0.0, 1.5, -2.25, f32::MAX, 1e-30, 123.456];
        let valid = vec![1.0, 1.0, 0.0, 1.0, 0.0, 1.0];
        let variance = vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
        let sha = write_pose_result_exr(&RealStorage, &path, w, h, &value, &valid, &variance)
            .expect("write");
        assert_eq!(sha, planes_sha256(&[&value, &valid, &variance]));
        assert_ne!(sha, f32_sha256(&value), "the mask and the variance are hashed too");

        let image = read_exr_channels(&path).expect("read");
        assert_eq!((image.width, image.height), (w, h));
        assert_eq!(image.channel("H").expect("H"), value.as_slice());
        assert_eq!(image.channel("valid").expect("valid"), valid.as_slice());
        assert_eq!(
            image.channel("variance").expect("variance"),
            variance.as_slice()
        );
        assert_eq!(
            image.attributes.get("vilcap_kind").map(String::as_str),
            Some("pose-result")
        );
    }

    #[test]
    fn checksums_are_of_little_endian_bytes() {
        // sha256 of the bytes 01 00 02 00, computed independently.
        let expected = hex::encode(Sha256::digest([1u8, 0, 2, 0]));
        assert_eq!(samples_sha256(&[1, 2]), expected);
        let expected_f32 = hex::encode(Sha256::digest(1.0f32.to_le_bytes()));
        assert_eq!(f32_sha256(&[1.0]), expected_f32);
    }
}
