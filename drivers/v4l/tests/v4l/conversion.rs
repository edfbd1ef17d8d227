//! The public conversion and format rules, as a caller outside the crate sees them.

use vilcap_api::PixelFormat;
use vilcap_v4l::{classify, convert, formats, ConvertError, RawImage};

#[test]
fn every_accepted_format_converts_a_padded_buffer() {
    for entry in formats::ACCEPTED {
        let (w, h, pad) = (3u32, 2u32, 5usize);
        let bps = entry.bytes_per_sample();
        let mut bytes = Vec::new();
        let mut expect = Vec::new();
        for row in 0..h {
            for col in 0..w {
                let v = (row * 100 + col + 1) as u16;
                expect.push(v);
                bytes.extend_from_slice(&v.to_le_bytes()[..bps]);
            }
            bytes.extend(std::iter::repeat_n(0xAB, pad));
        }
        let stride = w * bps as u32 + pad as u32;
        let s = convert(&RawImage { bytes: &bytes, fourcc: entry.fourcc, width: w, height: h, bytes_per_line: stride })
            .unwrap_or_else(|e| panic!("{}: {e}", entry.fourcc_name()));
        assert_eq!((s.format, s.bit_depth, s.width, s.height), (entry.format, entry.bit_depth, w, h));
        assert_eq!(s.samples, expect, "{}", entry.fourcc_name());
        // One byte short of the layout: an error, never a truncated frame.
        let needed = stride as usize * (h as usize - 1) + w as usize * bps;
        let short = convert(&RawImage { bytes: &bytes[..needed - 1], fourcc: entry.fourcc, width: w, height: h, bytes_per_line: stride });
        assert_eq!(short, Err(ConvertError::ShortBuffer { needed, got: needed - 1 }), "{}", entry.fourcc_name());
    }
}

#[test]
fn yuyv_and_mjpeg_are_refused_for_measurement_with_the_reason() {
    for (fourcc, why) in [(b"YUYV", "gamma"), (b"MJPG", "lossy")] {
        let e = classify(*fourcc).unwrap_err();
        let text = e.to_string();
        assert!(text.contains(std::str::from_utf8(fourcc).unwrap()) && text.contains(why), "{text}");
        let r = convert(&RawImage { bytes: &[0; 16], fourcc: *fourcc, width: 2, height: 2, bytes_per_line: 0 });
        assert_eq!(r, Err(e));
    }
}

#[test]
fn the_table_gives_each_vilcap_format_its_v4l2_sources() {
    let mono16: Vec<String> =
        formats::ACCEPTED.iter().filter(|e| e.format == PixelFormat::Mono16).map(|e| e.fourcc_name()).collect();
    assert_eq!(mono16, ["Y16 ", "Y12 ", "Y10 "]);
    assert!(formats::ACCEPTED.iter().all(|e| e.format != PixelFormat::Rgb16), "no V4L2 format maps to Rgb16");
}
