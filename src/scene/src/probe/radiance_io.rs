//! Radiance HDR files (`.hdr`, `.pic`: RGBE, "32-bit_rle_rgbe"), through the `image`
//! crate's codec (`image::codecs::hdr::{HdrDecoder, HdrEncoder}`); no RGBE is
//! hand-written here.
//!
//! Reading: the standard orientation `-Y <h> +X <w>` (row 0 at the top, which is what
//! the codec supports; other orientations and XYZE files are refused by it, with its
//! reason in the error). Files that start with `#?RADIANCE` are read strictly; others
//! (old `.pic` files, `#?RGBE`) leniently. Values are divided by the header's
//! `EXPOSURE` (the product of all such lines) and `COLORCORR`, which is what the
//! Radiance format says turns stored values back into radiance; a file without them is
//! returned as stored. A pixel aspect ratio other than 1 is refused: the layouts assume
//! square pixels. A header size the file cannot hold even run-length encoded is refused
//! before anything is allocated for it.
//!
//! Writing: RGBE keeps 8 bits of mantissa shared by the three channels; the codec
//! truncates, so a channel may lose up to 2⁻⁷ of the largest channel. NaN, infinite and negative values are refused,
//! as are values above [`RGBE_MAX`]; pixels whose largest channel is below
//! `f32::MIN_POSITIVE` (1.2e-38) are written as black, because the codec's exponent
//! wraps for them.

use std::io::Cursor;
use std::path::Path;

use image::codecs::hdr::{HdrDecoder, HdrEncoder};
use image::{ImageDecoder, Rgb};

use super::file_bytes::{read_all, refuse_bad_texels, write_atomically};
use super::file_error::{ProbeFileError, ProbeFileResult};
use super::hdr_image::HdrImage;

/// The largest value an RGBE pixel holds (exponent 255, mantissa 255): 255 · 2¹¹⁹.
pub const RGBE_MAX: f32 = 255.0 * (1u128 << 119) as f32;

fn hdr_err(path: &Path, reason: impl Into<String>) -> ProbeFileError {
    ProbeFileError::RadianceHdr { path: path.to_path_buf(), reason: reason.into() }
}

/// Reads a Radiance HDR file; row 0 of the result is the top of the picture.
pub fn read_radiance_hdr(path: &Path) -> ProbeFileResult<HdrImage> {
    let bytes = read_all(path)?;
    let strict = bytes.starts_with(b"#?RADIANCE");
    let decoder = HdrDecoder::with_strictness(Cursor::new(&bytes[..]), strict)
        .map_err(|e| hdr_err(path, format!("cannot decode the header: {e}")))?;
    let meta = decoder.metadata();
    if let Some(aspect) = meta.pixel_aspect_ratio {
        if (aspect - 1.0).abs() > 1e-3 {
            return Err(hdr_err(path, format!("PIXASPECT={aspect}: only square pixels are supported")));
        }
    }
    let exposure = meta.exposure.unwrap_or(1.0);
    let colour_correction = meta.color_correction.map_or([1.0; 3], |(r, g, b)| [r, g, b]);
    let divisors = colour_correction.map(|c| exposure * c);
    if let Some(bad) = divisors.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
        return Err(hdr_err(
            path,
            format!("EXPOSURE {exposure} × COLORCORR {colour_correction:?} gives {bad}: must be finite and > 0"),
        ));
    }
    let (width, height) = decoder.dimensions();
    let (width, height) = (width as usize, height as usize);
    // Refuse a size the file cannot hold before allocating for it: run-length coding
    // packs at most 127 equal bytes into 2, so 4 bytes a pixel shrink at most 63.5×.
    let least_bytes = (width as f64) * (height as f64) * 4.0 / 63.5;
    if least_bytes > bytes.len() as f64 {
        return Err(hdr_err(
            path,
            format!(
                "the header's {width}x{height} needs at least {least_bytes:.0} bytes even                  run-length encoded; the file has {}",
                bytes.len()
            ),
        ));
    }
    let mut buffer = vec![0u8; width * height * 12];
    decoder
        .read_image(&mut buffer)
        .map_err(|e| hdr_err(path, format!("cannot decode the pixels: {e}")))?;
    let rgb = buffer
        .chunks_exact(12)
        .map(|px| {
            let channel = |i: usize| {
                f32::from_ne_bytes([px[4 * i], px[4 * i + 1], px[4 * i + 2], px[4 * i + 3]])
            };
            [0, 1, 2].map(|i| channel(i) / divisors[i])
        })
        .collect();
    HdrImage::new(width, height, rgb).map_err(|e| hdr_err(path, e.to_string()))
}

/// Writes `image` (row 0 = top) as a Radiance HDR file (orientation `-Y h +X w`).
pub fn write_radiance_hdr(path: &Path, image: &HdrImage) -> ProbeFileResult<()> {
    refuse_bad_texels(path, image)?;
    if let Some(v) = image.rgb().iter().flatten().find(|v| **v > RGBE_MAX) {
        return Err(hdr_err(path, format!("value {v} is above the largest RGBE value {RGBE_MAX}")));
    }
    let pixels: Vec<Rgb<f32>> = image
        .rgb()
        .iter()
        .map(|&px| {
            let largest = px[0].max(px[1]).max(px[2]);
            Rgb(if largest < f32::MIN_POSITIVE { [0.0; 3] } else { px })
        })
        .collect();
    let mut bytes = Vec::new();
    HdrEncoder::new(&mut bytes)
        .encode(&pixels, image.width(), image.height())
        .map_err(|e| hdr_err(path, format!("cannot encode: {e}")))?;
    write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn within_rgbe_precision(got: [f32; 3], want: [f32; 3]) -> bool {
        let largest = want[0].max(want[1]).max(want[2]);
        // Truncation to an 8-bit mantissa shared at the largest channel's exponent: one
        // step is 2^e/256 with 2^(e−1) ≤ largest < 2^e, so under largest/128.
        (0..3).all(|c| (got[c] - want[c]).abs() <= largest / 128.0 + f32::MIN_POSITIVE)
    }

    fn decades_image(width: usize, height: usize) -> HdrImage {
        // Six decades and distinct colours, so rows, columns or channels cannot swap unseen.
        let rgb = (0..width * height)
            .map(|i| {
                let scale = 10f32.powi((i % 7) as i32 - 2);
                [scale, 0.5 * scale * (i % 3) as f32, 0.01 * scale + (i / width) as f32]
            })
            .collect();
        HdrImage::new(width, height, rgb).expect("shape")
    }

    #[test]
    fn round_trip_is_within_rgbe_precision_flat_and_run_length_encoded() {
        let dir = tempfile::tempdir().expect("tempdir");
        // Width 5 is written flat by the codec, 40 run-length encoded.
        for (width, height) in [(5, 3), (40, 20)] {
            let path = dir.path().join(format!("p{width}.hdr"));
            let image = decades_image(width, height);
            write_radiance_hdr(&path, &image).expect("write");
            let back = read_radiance_hdr(&path).expect("read");
            assert_eq!((back.width(), back.height()), (width, height));
            for (got, want) in back.rgb().iter().zip(image.rgb()) {
                assert!(within_rgbe_precision(*got, *want), "{got:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn row_zero_is_the_first_scanline_of_the_file() {
        // An RGBE file built by hand (flat pixels, width < 8): the first scanline after
        // the "-Y 2 +X 1" line is the top row.
        let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 1\n".to_vec();
        bytes.extend_from_slice(&[128, 0, 0, 129]); // 128 · 2^(129−136) = 1.0 red
        bytes.extend_from_slice(&[0, 128, 0, 130]); // 2.0 green
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("hand.hdr");
        std::fs::write(&path, &bytes).expect("write");
        let image = read_radiance_hdr(&path).expect("read");
        assert_eq!(image.pixel(0, 0), Some([1.0, 0.0, 0.0]));
        assert_eq!(image.pixel(1, 0), Some([0.0, 2.0, 0.0]));
    }

    #[test]
    fn exposure_and_colour_correction_are_divided_out() {
        let mut bytes =
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=2\nEXPOSURE=2\nCOLORCORR=1 2 0.5\n\n-Y 1 +X 1\n"
                .to_vec();
        bytes.extend_from_slice(&[128, 128, 128, 131]); // 4.0 in each channel
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("exposed.hdr");
        std::fs::write(&path, &bytes).expect("write");
        assert_eq!(read_radiance_hdr(&path).expect("read").pixel(0, 0), Some([1.0, 0.5, 2.0]));
    }

    #[test]
    fn old_pic_without_the_radiance_signature_is_read() {
        let mut bytes = b"#?RGBE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 1\n".to_vec();
        bytes.extend_from_slice(&[128, 64, 32, 129]);
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("old.pic");
        std::fs::write(&path, &bytes).expect("write");
        assert_eq!(read_radiance_hdr(&path).expect("read").pixel(0, 0), Some([1.0, 0.5, 0.25]));
    }

    #[test]
    fn bad_files_and_unwritable_values_are_errors_naming_the_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("garbage.hdr");
        std::fs::write(&path, b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 4\n\x01\x02").expect("write");
        let message = read_radiance_hdr(&path).expect_err("truncated").to_string();
        assert!(message.contains("garbage.hdr") && message.contains("pixels"), "{message}");

        let huge = dir.path().join("huge.hdr");
        std::fs::write(&huge, b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 30000 +X 30000\n\x02\x02").expect("write");
        let message = read_radiance_hdr(&huge).expect_err("cannot fit").to_string();
        assert!(message.contains("huge.hdr") && message.contains("30000x30000"), "{message}");

        let xyze = dir.path().join("xyz.hdr");
        std::fs::write(&xyze, b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n\0\0\0\0").expect("write");
        let message = read_radiance_hdr(&xyze).expect_err("xyze").to_string();
        assert!(message.contains("xyz.hdr") && message.contains("header"), "{message}");

        let out = dir.path().join("big.hdr");
        let big = HdrImage::new(1, 1, vec![[f32::MAX, 0.0, 0.0]]).expect("shape");
        let message = write_radiance_hdr(&out, &big).expect_err("too large").to_string();
        assert!(message.contains("big.hdr") && message.contains("largest RGBE"), "{message}");
        let negative = HdrImage::new(1, 1, vec![[-1.0, 0.0, 0.0]]).expect("shape");
        assert!(write_radiance_hdr(&out, &negative).is_err());
        assert!(!out.exists());
    }

    #[test]
    fn the_largest_value_survives_and_tiny_values_become_black() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("range.hdr");
        let image = HdrImage::new(2, 1, vec![[RGBE_MAX, 0.0, 0.0], [1e-39, 0.0, 0.0]]).expect("shape");
        write_radiance_hdr(&path, &image).expect("write");
        let back = read_radiance_hdr(&path).expect("read");
        assert_eq!(back.pixel(0, 0), Some([RGBE_MAX, 0.0, 0.0]));
        assert_eq!(back.pixel(0, 1), Some([0.0; 3]));
    }
}
