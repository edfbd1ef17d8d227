//! TIFF and DNG pixels, decoded by the `tiff` crate, as the samples the sensor delivered:
//! 8- or 16-bit, mono, RGGB CFA or RGB, widened to the frame's 16-bit container and never
//! scaled. The bit depth is the DNG WhiteLevel's where there is one (a 12-bit sensor in a
//! 16-bit container says 12), BitsPerSample otherwise.

use crate::error::StillError;
use crate::tiff_layout::{self, LayoutError, Patched, PHOTOMETRIC_CFA, PHOTOMETRIC_LINEAR_RAW};
use std::path::Path;
use tiff::decoder::ifd::Value;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;
use tiff::ColorType;
use vilcap_api::PixelFormat;

const TAG_CFA_REPEAT_PATTERN_DIM: u16 = 33421;
const TAG_CFA_PATTERN: u16 = 33422;
const TAG_BLACK_LEVEL: u16 = 50714;
const TAG_WHITE_LEVEL: u16 = 50717;
/// JPEG compression; DNG cameras use it for lossless JPEG (SOF3).
const COMPRESSION_JPEG: u16 = 7;

/// The largest decoded image accepted (a 100 MP RGB16 frame is 600 MB).
const MAX_DECODED_BYTES: usize = 1 << 30;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RawImage {
    pub width: u32,
    pub height: u32,
    pub pixel_format: PixelFormat,
    pub bit_depth: u32,
    pub white_level: Option<u32>,
    /// DNG BlackLevel, averaged over the CFA positions, where present.
    pub black_level: Option<f64>,
    pub samples: Vec<u16>,
}

pub(crate) fn decode_tiff(path: &Path, bytes: &[u8]) -> Result<RawImage, StillError> {
    let layout = match tiff_layout::walk(bytes) {
        Ok(layout) => layout,
        Err(LayoutError::Truncated(reason)) => return Err(StillError::Incomplete { path: path.into(), reason, waited_secs: None }),
        Err(LayoutError::Malformed(reason)) => {
            return Err(StillError::Undecodable { path: path.into(), field: "TIFF structure".into(), reason })
        }
    };
    let no_patches = Vec::new();
    let patches = layout.as_ref().map_or(&no_patches, |l| &l.patches);
    let mut limits = Limits::default();
    limits.decoding_buffer_size = MAX_DECODED_BYTES;
    limits.intermediate_buffer_size = MAX_DECODED_BYTES;
    let undecodable = |field: &str, e: tiff::TiffError| StillError::Undecodable { path: path.into(), field: field.into(), reason: e.to_string() };
    let unsupported = |field: &str, reason: String| StillError::Unsupported { path: path.into(), field: field.into(), reason };

    let mut dec = Decoder::new(Patched::new(bytes, patches))
        .map_err(|e| undecodable("image directory", e))?
        .with_limits(limits);
    let (width, height) = dec.dimensions().map_err(|e| undecodable("ImageWidth/ImageLength", e))?;
    if width == 0 || height == 0 {
        return Err(unsupported("ImageWidth/ImageLength", format!("{width}x{height} has no pixels")));
    }
    let photometric = layout.as_ref().map_or_else(|| dec.find_tag_unsigned::<u16>(Tag::PhotometricInterpretation).ok().flatten().unwrap_or(1), |l| l.photometric);
    let sample_format = dec.find_tag_unsigned::<u16>(Tag::SampleFormat).ok().flatten().unwrap_or(1);
    if sample_format != 1 {
        return Err(unsupported("SampleFormat", format!("{sample_format}; only unsigned integer samples are counts")));
    }
    let colortype = dec.colortype().map_err(|e| unsupported("PhotometricInterpretation/SamplesPerPixel", e.to_string()))?;
    let (pixel_format, container_bits) = pixel_format(path, &mut dec, photometric, colortype)?;

    let compression = dec.find_tag_unsigned::<u16>(Tag::Compression).ok().flatten().unwrap_or(1);
    let decoded = dec.read_image().map_err(|e| {
        if compression == COMPRESSION_JPEG {
            unsupported(
                "Compression",
                format!("7 (JPEG; in a DNG, lossless JPEG) does not decode with the tiff crate ({e}); save the DNG uncompressed"),
            )
        } else {
            undecodable("pixel data", e)
        }
    })?;
    let samples: Vec<u16> = match decoded {
        DecodingResult::U8(v) => v.into_iter().map(u16::from).collect(),
        DecodingResult::U16(v) => v,
        _ => return Err(unsupported("BitsPerSample", "samples wider than 16 bits".into())),
    };
    let expected = width as usize * height as usize * pixel_format.channels();
    if samples.len() != expected {
        return Err(StillError::Undecodable {
            path: path.into(),
            field: "pixel data".into(),
            reason: format!("{} samples decoded, {width}x{height} needs {expected}", samples.len()),
        });
    }

    let white_level = numbers(dec.find_tag(Tag::Unknown(TAG_WHITE_LEVEL)).ok().flatten())
        .and_then(|v| v.into_iter().fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x)))))
        .map(|w| w.round() as u64);
    let container_max = (1u64 << container_bits) - 1;
    let white_level = match white_level {
        Some(w) if w == 0 || w > container_max => {
            return Err(StillError::Undecodable {
                path: path.into(),
                field: "WhiteLevel".into(),
                reason: format!("{w} does not fit {container_bits}-bit samples"),
            })
        }
        Some(w) => Some(w as u32),
        None => None,
    };
    let bit_depth = white_level.map_or(container_bits, |w| 32 - w.leading_zeros());
    let black_level = numbers(dec.find_tag(Tag::Unknown(TAG_BLACK_LEVEL)).ok().flatten())
        .filter(|v| !v.is_empty())
        .map(|v| v.iter().sum::<f64>() / v.len() as f64);
    Ok(RawImage { width, height, pixel_format, bit_depth, white_level, black_level, samples })
}

/// The frame format for a photometric interpretation and sample layout, and the
/// container's bits per sample.
fn pixel_format<R: std::io::Read + std::io::Seek>(
    path: &Path,
    dec: &mut Decoder<R>,
    photometric: u16,
    colortype: ColorType,
) -> Result<(PixelFormat, u32), StillError> {
    let unsupported = |field: &str, reason: String| StillError::Unsupported { path: path.into(), field: field.into(), reason };
    let bits = |b: u8| match b {
        8 | 16 => Ok(b as u32),
        other => Err(unsupported("BitsPerSample", format!("{other}; 8 or 16 bits per sample are read"))),
    };
    match (photometric, colortype) {
        (1, ColorType::Gray(8)) => Ok((PixelFormat::Mono8, 8)),
        (1, ColorType::Gray(b)) => Ok((PixelFormat::Mono16, bits(b)?)),
        (PHOTOMETRIC_CFA, ColorType::Gray(b)) => {
            check_rggb(path, dec)?;
            Ok((PixelFormat::BayerRggb16, bits(b)?))
        }
        (2 | PHOTOMETRIC_LINEAR_RAW, ColorType::RGB(b)) => Ok((PixelFormat::Rgb16, bits(b)?)),
        (0, _) => Err(unsupported("PhotometricInterpretation", "0 (WhiteIsZero): inverted values are not sensor counts".into())),
        (p, c) => Err(unsupported("PhotometricInterpretation/SamplesPerPixel", format!("photometric {p} with {c:?}; mono, RGGB CFA or RGB are read"))),
    }
}

/// vilcap's frames carry one mosaic, RGGB; any other is refused rather than mislabelled.
fn check_rggb<R: std::io::Read + std::io::Seek>(path: &Path, dec: &mut Decoder<R>) -> Result<(), StillError> {
    let unsupported = |field: &str, reason: String| StillError::Unsupported { path: path.into(), field: field.into(), reason };
    let dim = numbers(dec.find_tag(Tag::Unknown(TAG_CFA_REPEAT_PATTERN_DIM)).ok().flatten());
    let pattern = numbers(dec.find_tag(Tag::Unknown(TAG_CFA_PATTERN)).ok().flatten());
    match (dim, pattern) {
        (Some(d), Some(p)) if d == [2.0, 2.0] && p == [0.0, 1.0, 1.0, 2.0] => Ok(()),
        (Some(d), Some(p)) => Err(unsupported(
            "CFAPattern",
            format!("{}x{} pattern {}; frames carry RGGB only", d.first().unwrap_or(&0.0), d.get(1).unwrap_or(&0.0), cfa_name(&p)),
        )),
        _ => Err(unsupported("CFAPattern", "missing: which sample sees which colour is unknown".into())),
    }
}

fn cfa_name(p: &[f64]) -> String {
    p.iter().map(|&c| match c as u32 { 0 => 'R', 1 => 'G', 2 => 'B', 3 => 'C', 4 => 'M', 5 => 'Y', _ => '?' }).collect()
}

/// A tag's numbers, whatever integer or rational type the writer chose.
fn numbers(value: Option<Value>) -> Option<Vec<f64>> {
    fn one(v: &Value) -> Option<f64> {
        Some(match *v {
            Value::Byte(x) => x as f64,
            Value::Short(x) => x as f64,
            Value::Unsigned(x) => x as f64,
            Value::UnsignedBig(x) => x as f64,
            Value::Signed(x) => x as f64,
            Value::SignedShort(x) => x as f64,
            Value::Float(x) => x as f64,
            Value::Double(x) => x,
            Value::Rational(n, d) if d != 0 => n as f64 / d as f64,
            Value::SRational(n, d) if d != 0 => n as f64 / d as f64,
            _ => return None,
        })
    }
    match value? {
        Value::List(vs) => vs.iter().map(one).collect(),
        v => one(&v).map(|x| vec![x]),
    }
}
