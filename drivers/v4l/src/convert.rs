//! A captured V4L2 buffer as vilcap samples: pure, so every layout rule is tested
//! without a device.
//!
//! V4L2 lays an image out in lines of `bytesperline` bytes, which may be longer than
//! the pixels need (padding for DMA alignment); the padding is skipped. A buffer too
//! short for the declared layout is an error, never a truncated frame. 16-bit
//! containers are little-endian (V4L2's order for `Y16 `, `Y1x `, `RGxx`). Samples
//! are as delivered: nothing is masked or shifted, `bit_depth` says how many bits
//! are significant.

use crate::formats::{self, FormatEntry};
use thiserror::Error;
use vilcap_api::PixelFormat;

#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum ConvertError {
    /// A format refused on purpose (see `formats::REFUSED`).
    #[error("{fourcc} is refused for measurement: {reason}")]
    Refused { fourcc: String, reason: String },
    /// A format this driver does not know how to read.
    #[error("{fourcc} is not a format this driver reads (it takes GREY, Y16, Y12, Y10, RGGB, RG16, RG12, RG10)")]
    Unknown { fourcc: String },
    #[error("empty image {width}x{height}")]
    Empty { width: u32, height: u32 },
    #[error("bytesperline {stride} is shorter than a line of pixels ({line_bytes} bytes)")]
    StrideTooSmall { stride: usize, line_bytes: usize },
    #[error("buffer holds {got} bytes, the layout needs {needed}")]
    ShortBuffer { needed: usize, got: usize },
    #[error("image {width}x{height} is too large to address")]
    TooLarge { width: u32, height: u32 },
}

/// One captured image as the kernel delivered it.
#[derive(Debug, Clone, Copy)]
pub struct RawImage<'a> {
    /// The buffer's used bytes (`bytesused`).
    pub bytes: &'a [u8],
    pub fourcc: [u8; 4],
    pub width: u32,
    pub height: u32,
    /// `bytesperline`; 0 means tightly packed (some drivers leave it unset).
    pub bytes_per_line: u32,
}

/// Samples and what they are.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    pub format: PixelFormat,
    pub bit_depth: u32,
    pub width: u32,
    pub height: u32,
    /// Row-major, one per pixel (every accepted format is one channel).
    pub samples: Vec<u16>,
}

/// The bytes the layout needs: every line but the last with its padding, the last
/// without (a driver need not pad the final line).
pub fn needed_bytes(entry: &FormatEntry, width: u32, height: u32, bytes_per_line: u32) -> Result<(usize, usize), ConvertError> {
    let too_large = ConvertError::TooLarge { width, height };
    if width == 0 || height == 0 {
        return Err(ConvertError::Empty { width, height });
    }
    let line_bytes = (width as usize)
        .checked_mul(entry.format.channels())
        .and_then(|n| n.checked_mul(entry.bytes_per_sample()))
        .ok_or(too_large.clone())?;
    let stride = if bytes_per_line == 0 { line_bytes } else { bytes_per_line as usize };
    if stride < line_bytes {
        return Err(ConvertError::StrideTooSmall { stride, line_bytes });
    }
    let needed = stride
        .checked_mul(height as usize - 1)
        .and_then(|n| n.checked_add(line_bytes))
        .ok_or(too_large)?;
    Ok((stride, needed))
}

/// The image's samples, or why it cannot be read.
pub fn convert(raw: &RawImage<'_>) -> Result<Samples, ConvertError> {
    let entry = formats::classify(raw.fourcc)?;
    let (stride, needed) = needed_bytes(&entry, raw.width, raw.height, raw.bytes_per_line)?;
    if raw.bytes.len() < needed {
        return Err(ConvertError::ShortBuffer { needed, got: raw.bytes.len() });
    }
    let per_line = raw.width as usize * entry.format.channels();
    let mut samples = Vec::with_capacity(per_line * raw.height as usize);
    for row in 0..raw.height as usize {
        let start = row * stride;
        let line = &raw.bytes[start..start + per_line * entry.bytes_per_sample()];
        if entry.bytes_per_sample() == 1 {
            samples.extend(line.iter().map(|&b| b as u16));
        } else {
            samples.extend(line.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]])));
        }
    }
    Ok(Samples { format: entry.format, bit_depth: entry.bit_depth, width: raw.width, height: raw.height, samples })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(bytes: &[u8], fourcc: &[u8; 4], width: u32, height: u32, bytes_per_line: u32) -> Result<Samples, ConvertError> {
        convert(&RawImage { bytes, fourcc: *fourcc, width, height, bytes_per_line })
    }

    /// 16-bit little-endian lines of `values`, each padded with `pad` bytes of 0xEE.
    fn le16_lines(lines: &[&[u16]], pad: usize) -> Vec<u8> {
        let mut out = Vec::new();
        for line in lines {
            for v in *line {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend(std::iter::repeat_n(0xEE, pad));
        }
        out
    }

    #[test]
    fn grey_is_mono8_and_line_padding_is_skipped() {
        // 3x2, bytesperline 4: one padding byte per line.
        let bytes = [1, 2, 255, 0xEE, 4, 5, 6, 0xEE];
        let s = raw(&bytes, b"GREY", 3, 2, 4).unwrap();
        assert_eq!((s.format, s.bit_depth, s.width, s.height), (PixelFormat::Mono8, 8, 3, 2));
        assert_eq!(s.samples, vec![1, 2, 255, 4, 5, 6]);
        // Tightly packed, and bytesperline 0 meaning packed.
        assert_eq!(raw(&[1, 2, 3, 4], b"GREY", 2, 2, 2).unwrap().samples, vec![1, 2, 3, 4]);
        assert_eq!(raw(&[1, 2, 3, 4], b"GREY", 2, 2, 0).unwrap().samples, vec![1, 2, 3, 4]);
    }

    #[test]
    fn y16_is_little_endian_mono16_with_16_significant_bits() {
        let bytes = le16_lines(&[&[0x1234, 0xFFFF], &[0x0001, 0x8000]], 4);
        let s = raw(&bytes, b"Y16 ", 2, 2, 8).unwrap();
        assert_eq!((s.format, s.bit_depth), (PixelFormat::Mono16, 16));
        assert_eq!(s.samples, vec![0x1234, 0xFFFF, 0x0001, 0x8000]);
    }

    #[test]
    fn y10_and_y12_keep_their_samples_unmasked_and_say_their_depth() {
        // A value above 10 bits passes through as delivered: nothing is masked.
        let bytes = le16_lines(&[&[1023, 0], &[512, 0xF3FF]], 2);
        let s = raw(&bytes, b"Y10 ", 2, 2, 6).unwrap();
        assert_eq!((s.format, s.bit_depth), (PixelFormat::Mono16, 10));
        assert_eq!(s.samples, vec![1023, 0, 512, 0xF3FF]);
        let bytes = le16_lines(&[&[4095, 7]], 0);
        let s = raw(&bytes, b"Y12 ", 2, 1, 4).unwrap();
        assert_eq!((s.format, s.bit_depth, s.samples), (PixelFormat::Mono16, 12, vec![4095, 7]));
    }

    #[test]
    fn eight_bit_rggb_is_widened_into_the_bayer_container() {
        // R G / G B, with two padding bytes per line.
        let bytes = [200, 100, 0xEE, 0xEE, 101, 50, 0xEE, 0xEE];
        let s = raw(&bytes, b"RGGB", 2, 2, 4).unwrap();
        assert_eq!((s.format, s.bit_depth), (PixelFormat::BayerRggb16, 8));
        assert_eq!(s.samples, vec![200, 100, 101, 50]);
    }

    #[test]
    fn sixteen_bit_bayer_containers_say_their_depth() {
        for (fourcc, depth) in [(b"RG16", 16), (b"RG12", 12), (b"RG10", 10)] {
            let bytes = le16_lines(&[&[1, 2], &[3, 4]], 2);
            let s = raw(&bytes, fourcc, 2, 2, 6).unwrap();
            assert_eq!((s.format, s.bit_depth), (PixelFormat::BayerRggb16, depth));
            assert_eq!(s.samples, vec![1, 2, 3, 4]);
        }
    }

    #[test]
    fn the_last_line_need_not_carry_its_padding() {
        let mut bytes = le16_lines(&[&[9, 8], &[7, 6]], 4);
        bytes.truncate(bytes.len() - 4);
        assert_eq!(raw(&bytes, b"Y16 ", 2, 2, 8).unwrap().samples, vec![9, 8, 7, 6]);
        // Trailing bytes beyond the layout are ignored (a driver's rounded sizeimage).
        let mut long = le16_lines(&[&[9, 8], &[7, 6]], 4);
        long.extend([0u8; 16]);
        assert_eq!(raw(&long, b"Y16 ", 2, 2, 8).unwrap().samples, vec![9, 8, 7, 6]);
    }

    #[test]
    fn a_short_buffer_is_an_error_never_a_truncated_frame() {
        let mut bytes = le16_lines(&[&[1, 2]], 4);
        bytes.extend_from_slice(&3u16.to_le_bytes());
        assert_eq!(raw(&bytes, b"Y16 ", 2, 2, 8), Err(ConvertError::ShortBuffer { needed: 12, got: 10 }));
        assert_eq!(raw(&[1, 2, 3], b"GREY", 2, 2, 2), Err(ConvertError::ShortBuffer { needed: 4, got: 3 }));
        assert_eq!(raw(&[], b"GREY", 1, 1, 0), Err(ConvertError::ShortBuffer { needed: 1, got: 0 }));
    }

    #[test]
    fn impossible_layouts_are_errors() {
        assert_eq!(raw(&[0; 8], b"Y16 ", 2, 2, 3), Err(ConvertError::StrideTooSmall { stride: 3, line_bytes: 4 }));
        assert_eq!(raw(&[0; 8], b"GREY", 0, 2, 0), Err(ConvertError::Empty { width: 0, height: 2 }));
        assert_eq!(raw(&[], b"GREY", 4, 0, 0), Err(ConvertError::Empty { width: 4, height: 0 }));
        assert_eq!(
            raw(&[], b"Y16 ", u32::MAX, u32::MAX, 0),
            Err(ConvertError::TooLarge { width: u32::MAX, height: u32::MAX })
        );
    }

    #[test]
    fn refused_and_unknown_formats_are_never_converted() {
        let bytes = [0u8; 64];
        for fourcc in [b"YUYV", b"MJPG", b"BA81"] {
            match raw(&bytes, fourcc, 2, 2, 0) {
                Err(ConvertError::Refused { fourcc: name, reason }) => {
                    assert_eq!(name.as_bytes(), fourcc);
                    assert!(!reason.is_empty());
                }
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(raw(&bytes, b"XR24", 2, 2, 0), Err(ConvertError::Unknown { fourcc: "XR24".into() }));
    }
}
