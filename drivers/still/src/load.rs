//! One still file to one frame: the format told by its first bytes (not its name), the
//! refusals that depend on the use, the EXIF, the pixels, and the frame's metadata.

use crate::error::StillError;
use crate::exif_read::{read_exif, StillExif};
use crate::jpeg::{decode_jpeg, is_jpeg, JPEG_NON_LINEAR};
use crate::raw::{decode_tiff, RawImage};
use std::path::{Path, PathBuf};
use vilcap_api::{ClockTime, Frame, FrameMeta};

/// What the frames are for; it decides which formats are acceptable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StillUse {
    /// A multiplexed sequence: frames are combined linearly, so values must be
    /// proportional to exposure (raw only; JPEG is refused).
    #[default]
    Multiplexed,
    /// A plain use where linearity does not matter (a texture, a preview): JPEG accepted.
    Plain,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LoadOptions {
    pub usage: StillUse,
    /// The exposure of files that do not record one (a manual lens, an EXIF-less export).
    /// Never overrides a file's own ExposureTime.
    pub stated_exposure_secs: Option<f64>,
    /// The camera name the frames carry.
    pub camera_name: String,
    /// The ISO taken as 0 dB gain (the camera's base ISO): `gain_db = 20 log10(ISO / base_iso)`.
    pub base_iso: f64,
    /// The pedestal of files without a DNG BlackLevel.
    pub pedestal_counts: f64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { usage: StillUse::Multiplexed, stated_exposure_secs: None, camera_name: "still".into(), base_iso: 100.0, pedestal_counts: 0.0 }
    }
}

/// A still's EXIF without its pixels: enough to match files to plan steps.
#[derive(Debug, Clone, PartialEq)]
pub struct StillHeader {
    pub path: PathBuf,
    pub exif: StillExif,
}

/// A decoded still: its file, its EXIF and the frame the engine uses.
#[derive(Debug, Clone, PartialEq)]
pub struct StillFrame {
    pub path: PathBuf,
    pub exif: StillExif,
    pub frame: Frame,
    /// DNG WhiteLevel, where present (the frame's `bit_depth` rounds it up to whole bits).
    pub white_level: Option<u32>,
}

/// What the matcher needs of a file, decoded or not.
pub trait StillRecord {
    fn path(&self) -> &Path;
    fn exif(&self) -> &StillExif;
}

impl StillRecord for StillHeader {
    fn path(&self) -> &Path {
        &self.path
    }
    fn exif(&self) -> &StillExif {
        &self.exif
    }
}

impl StillRecord for StillFrame {
    fn path(&self) -> &Path {
        &self.path
    }
    fn exif(&self) -> &StillExif {
        &self.exif
    }
}

/// Where a frame sits in its stream and on the engine's clock.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct FrameTiming {
    pub sequence_number: u64,
    pub exposure_start: ClockTime,
    pub received: ClockTime,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Tiff,
    Jpeg,
}

/// Loads one file as it is now. A file without clock context (an import) gets sequence
/// number 1 and clock times zero; [`crate::PhotoSet`] and [`crate::StillFolder`] number them.
pub fn load_still(path: impl AsRef<Path>, options: &LoadOptions) -> Result<StillFrame, StillError> {
    let path = path.as_ref();
    let bytes = read(path)?;
    still_from_bytes(path, &bytes, options, FrameTiming { sequence_number: 1, ..FrameTiming::default() })
}

/// Reads the EXIF only (and refuses what the use refuses), without decoding pixels.
pub fn read_header(path: impl AsRef<Path>, options: &LoadOptions) -> Result<StillHeader, StillError> {
    let path = path.as_ref();
    let bytes = read(path)?;
    let format = format_of(path, &bytes)?;
    refuse_for_use(path, format, options)?;
    if format == Format::Tiff {
        // Completeness first: a half-written file must read as incomplete, not as one
        // whose EXIF is missing.
        if let Err(crate::tiff_layout::LayoutError::Truncated(reason)) = crate::tiff_layout::walk(&bytes) {
            return Err(StillError::Incomplete { path: path.into(), reason, waited_secs: None });
        }
    }
    let exif = read_exif(path, &bytes, options.stated_exposure_secs)?;
    Ok(StillHeader { path: path.into(), exif })
}

pub(crate) fn read(path: &Path) -> Result<Vec<u8>, StillError> {
    std::fs::read(path).map_err(|e| StillError::Io { path: path.into(), message: e.to_string() })
}

pub(crate) fn still_from_bytes(path: &Path, bytes: &[u8], options: &LoadOptions, timing: FrameTiming) -> Result<StillFrame, StillError> {
    let format = format_of(path, bytes)?;
    refuse_for_use(path, format, options)?;
    // Pixels before EXIF: the pixel decoder tells a half-written file from a finished one.
    let image = match format {
        Format::Tiff => decode_tiff(path, bytes)?,
        Format::Jpeg => decode_jpeg(path, bytes)?,
    };
    let exif = read_exif(path, bytes, options.stated_exposure_secs)?;
    Ok(assemble(path, exif, image, options, timing))
}

fn format_of(path: &Path, bytes: &[u8]) -> Result<Format, StillError> {
    if bytes.is_empty() {
        return Err(StillError::Incomplete { path: path.into(), reason: "the file is empty".into(), waited_secs: None });
    }
    if bytes.starts_with(b"II*\0") || bytes.starts_with(b"MM\0*") || bytes.starts_with(b"II+\0") || bytes.starts_with(b"MM\0+") {
        return Ok(Format::Tiff);
    }
    if is_jpeg(bytes) {
        return Ok(Format::Jpeg);
    }
    // Too short to tell is a file still being written.
    if bytes.len() < 4 {
        return Err(StillError::Incomplete { path: path.into(), reason: format!("only {} bytes", bytes.len()), waited_secs: None });
    }
    let head: Vec<String> = bytes.iter().take(8).map(|b| format!("{b:02x}")).collect();
    Err(StillError::Unsupported {
        path: path.into(),
        field: "file format".into(),
        reason: format!("first bytes {} are neither TIFF/DNG nor JPEG (vendor raws such as CR3/NEF: convert to DNG)", head.join(" ")),
    })
}

fn refuse_for_use(path: &Path, format: Format, options: &LoadOptions) -> Result<(), StillError> {
    if format == Format::Jpeg && options.usage == StillUse::Multiplexed {
        return Err(StillError::NonLinear { path: path.into(), format: "JPEG", reason: JPEG_NON_LINEAR.into() });
    }
    Ok(())
}

fn assemble(path: &Path, exif: StillExif, image: RawImage, options: &LoadOptions, timing: FrameTiming) -> StillFrame {
    let gain_db = match exif.iso {
        Some(iso) if options.base_iso > 0.0 => 20.0 * (iso as f64 / options.base_iso).log10(),
        _ => 0.0,
    };
    let meta = FrameMeta {
        camera: options.camera_name.clone(),
        sequence_number: timing.sequence_number,
        exposure_secs: exif.exposure_secs,
        gain_db,
        pixel_format: image.pixel_format,
        bit_depth: image.bit_depth,
        pedestal_counts: image.black_level.unwrap_or(options.pedestal_counts),
        exposure_start: timing.exposure_start,
        device_timestamp_secs: exif.captured_at.map(|t| t.camera_clock_secs()),
        received: timing.received,
        width: image.width,
        height: image.height,
    };
    StillFrame { path: path.into(), exif, frame: Frame { meta, samples: image.samples }, white_level: image.white_level }
}
