//! Portable Float Map (PFM) files, hand-written (no crate in the workspace reads them).
//!
//! The format (Debevec's HDRShop definition, also netpbm's):
//! ```text
//! PF | Pf          magic: "PF" three channels (RGB), "Pf" one (grey)
//! <width> <height> decimal, > 0
//! <scale>          decimal, non-zero: negative = little-endian samples, positive = big-endian
//! <raster>         width × height × channels IEEE-754 f32, rows BOTTOM TO TOP, pixels
//!                  left to right, channels interleaved
//! ```
//! Header fields are separated by whitespace; exactly one whitespace byte (or a CR LF
//! pair, which some Windows tools write) ends the scale. `|scale|` is a unit hint that
//! readers in practice ignore; so does this one (the values are returned as stored).
//!
//! The reader returns the image with row 0 at the **top** ([`HdrImage`]'s order), so
//! the file's last raster row becomes row 0. A grey file is read as R = G = B. Any
//! malformed header, a truncated raster or bytes beyond it give
//! [`ProbeFileError::Pfm`] naming the file and the [`PfmProblem`].
//!
//! The writer writes `PF`, the scale `-1` (little-endian, as most tools do) and refuses
//! NaN, infinite and negative values.

use std::path::Path;

use super::file_bytes::{read_all, refuse_bad_texels, write_atomically};
use super::file_error::{PfmProblem, ProbeFileError, ProbeFileResult};
use super::hdr_image::HdrImage;

/// Reads a PFM file (colour or grey, either byte order); row 0 of the result is the top.
pub fn read_pfm(path: &Path) -> ProbeFileResult<HdrImage> {
    let bytes = read_all(path)?;
    decode_pfm(&bytes).map_err(|problem| ProbeFileError::Pfm { path: path.to_path_buf(), problem })
}

/// Writes `image` (row 0 = top) as a little-endian colour PFM.
pub fn write_pfm(path: &Path, image: &HdrImage) -> ProbeFileResult<()> {
    refuse_bad_texels(path, image)?;
    write_atomically(path, &encode_pfm(image))
}

/// The bytes of a little-endian colour PFM of `image`.
pub(crate) fn encode_pfm(image: &HdrImage) -> Vec<u8> {
    let header = format!("PF\n{} {}\n-1.0\n", image.width(), image.height());
    let mut bytes = Vec::with_capacity(header.len() + image.rgb().len() * 12);
    bytes.extend_from_slice(header.as_bytes());
    for value in image.flipped_rows().rgb().iter().flatten() {
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    bytes
}

pub(crate) fn decode_pfm(bytes: &[u8]) -> Result<HdrImage, PfmProblem> {
    let channels = match bytes.get(..2) {
        Some(b"PF") => 3,
        Some(b"Pf") => 1,
        _ => {
            let found = String::from_utf8_lossy(&bytes[..bytes.len().min(2)]).into_owned();
            return Err(PfmProblem::BadMagic { found });
        }
    };
    let mut cursor = HeaderCursor { bytes, pos: 2 };
    if !cursor.at_whitespace() {
        let found = String::from_utf8_lossy(&bytes[..bytes.len().min(8)]).into_owned();
        return Err(PfmProblem::BadMagic { found });
    }
    let width = cursor.dimension("width")?;
    let height = cursor.dimension("height")?;
    let scale_text = cursor.token("scale")?;
    let scale: f32 = scale_text.parse().map_err(|_| PfmProblem::BadField {
        field: "scale",
        found: scale_text.clone(),
        reason: "not a number",
    })?;
    if !scale.is_finite() || scale == 0.0 {
        return Err(PfmProblem::BadField {
            field: "scale",
            found: scale_text,
            reason: "must be finite and non-zero (its sign gives the byte order)",
        });
    }
    let raster_start = cursor.end_of_header()?;
    let little_endian = scale < 0.0;

    let expected_bytes = width
        .checked_mul(height)
        .and_then(|n| n.checked_mul(channels * 4))
        .ok_or(PfmProblem::BadField {
            field: "width",
            found: format!("{width} x {height}"),
            reason: "the image is too large to address",
        })?;
    let raster = &bytes[raster_start..];
    if raster.len() < expected_bytes {
        return Err(PfmProblem::Truncated { expected_bytes, found_bytes: raster.len() });
    }
    if raster.len() > expected_bytes {
        return Err(PfmProblem::TrailingBytes { expected_bytes, found_bytes: raster.len() });
    }
    let samples: Vec<f32> = raster
        .chunks_exact(4)
        .map(|b| {
            let b = [b[0], b[1], b[2], b[3]];
            if little_endian {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }
        })
        .collect();
    let rgb = if channels == 3 {
        samples.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
    } else {
        samples.iter().map(|&y| [y, y, y]).collect()
    };
    let bottom_up = HdrImage::new(width, height, rgb).map_err(|_| PfmProblem::BadField {
        field: "width",
        found: format!("{width} x {height}"),
        reason: "not a usable image size",
    })?;
    Ok(bottom_up.flipped_rows())
}

/// Walks the text header; positions are byte offsets into the file.
struct HeaderCursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl HeaderCursor<'_> {
    fn at_whitespace(&self) -> bool {
        self.bytes.get(self.pos).is_some_and(u8::is_ascii_whitespace)
    }

    /// The next whitespace-separated token (at most 32 bytes, so that a binary file
    /// misnamed .pfm is refused quickly).
    fn token(&mut self, field: &'static str) -> Result<String, PfmProblem> {
        while self.at_whitespace() {
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.at_whitespace() {
            self.pos += 1;
            if self.pos - start > 32 {
                let found = String::from_utf8_lossy(&self.bytes[start..self.pos]).into_owned();
                return Err(PfmProblem::BadField { field, found, reason: "far too long" });
            }
        }
        if self.pos == start || self.pos >= self.bytes.len() {
            // A field needs a whitespace byte after it: the file cannot end inside the header.
            return Err(PfmProblem::HeaderEnded { field });
        }
        Ok(String::from_utf8_lossy(&self.bytes[start..self.pos]).into_owned())
    }

    fn dimension(&mut self, field: &'static str) -> Result<usize, PfmProblem> {
        let text = self.token(field)?;
        match text.parse::<usize>() {
            Ok(n) if n > 0 => Ok(n),
            Ok(_) => Err(PfmProblem::BadField { field, found: text, reason: "must be at least 1" }),
            Err(_) => Err(PfmProblem::BadField {
                field,
                found: text,
                reason: "not a positive whole number",
            }),
        }
    }

    /// After the scale: one whitespace byte, or CR LF. Returns where the raster starts.
    fn end_of_header(&self) -> Result<usize, PfmProblem> {
        // `token` left pos on the whitespace byte that ends the scale.
        if self.bytes.get(self.pos..self.pos + 2) == Some(b"\r\n") {
            Ok(self.pos + 2)
        } else {
            Ok(self.pos + 1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_image() -> HdrImage {
        // Distinct values everywhere, so a row or channel swap cannot go unseen.
        let rgb = (0..12)
            .map(|i| [i as f32 + 0.25, 100.0 + i as f32, 1e-30 * (i + 1) as f32])
            .collect();
        HdrImage::new(4, 3, rgb).expect("shape")
    }

    /// A PFM built byte by byte from the spec, independent of the writer.
    fn hand_made(magic: &str, scale: &str, big_endian: bool, rows_bottom_up: &[Vec<f32>]) -> Vec<u8> {
        let width = rows_bottom_up[0].len() / if magic == "PF" { 3 } else { 1 };
        let mut bytes = format!("{magic}\n{width} {}\n{scale}\n", rows_bottom_up.len()).into_bytes();
        for value in rows_bottom_up.iter().flatten() {
            bytes.extend_from_slice(&if big_endian { value.to_be_bytes() } else { value.to_le_bytes() });
        }
        bytes
    }

    #[test]
    fn rows_are_bottom_to_top_in_either_byte_order() {
        // Bottom row first: red 1 at the bottom-left, red 2 at the top-right.
        let rows = vec![vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0], vec![0.0, 0.0, 0.0, 2.0, 0.5, 0.25]];
        for (scale, big_endian) in [("-1.0", false), ("1.0", true), ("-4.5", false), ("0.01", true)] {
            let image = decode_pfm(&hand_made("PF", scale, big_endian, &rows)).expect("valid PFM");
            assert_eq!((image.width(), image.height()), (2, 2));
            assert_eq!(image.pixel(1, 0), Some([1.0, 0.0, 0.0]), "scale {scale}: bottom-left");
            assert_eq!(image.pixel(0, 1), Some([2.0, 0.5, 0.25]), "scale {scale}: top-right");
        }
    }

    #[test]
    fn grey_files_are_read_as_equal_channels() {
        let rows = vec![vec![3.0, 4.0], vec![5.0, 6.0]];
        let image = decode_pfm(&hand_made("Pf", "-1", false, &rows)).expect("valid");
        assert_eq!(image.pixel(0, 0), Some([5.0; 3]));
        assert_eq!(image.pixel(1, 1), Some([4.0; 3]));
    }

    #[test]
    fn crlf_after_the_scale_is_accepted() {
        let mut bytes = b"PF\r\n1 1\r\n-1.0\r\n".to_vec();
        for v in [7.0f32, 8.0, 9.0] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(decode_pfm(&bytes).expect("valid").pixel(0, 0), Some([7.0, 8.0, 9.0]));
    }

    #[test]
    fn write_then_read_is_bit_for_bit_through_a_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("probe.pfm");
        let image = sample_image();
        write_pfm(&path, &image).expect("write");
        assert_eq!(read_pfm(&path).expect("read"), image);
        // The header is the documented one, and the first raster pixel is the bottom-left.
        let bytes = std::fs::read(&path).expect("bytes");
        let header = b"PF\n4 3\n-1.0\n";
        assert_eq!(&bytes[..header.len()], header);
        let first = f32::from_le_bytes(bytes[header.len()..header.len() + 4].try_into().expect("4"));
        assert_eq!(first, image.pixel(2, 0).expect("pixel")[0]);
    }

    #[test]
    fn malformed_headers_give_the_problem() {
        let body = [0u8; 12];
        let with = |header: &str| [header.as_bytes(), &body].concat();
        type Case = (Vec<u8>, fn(&PfmProblem) -> bool);
        let cases: Vec<Case> = vec![
            (with("P6\n1 1\n-1\n"), |p| matches!(p, PfmProblem::BadMagic { .. })),
            (with("PFX\n1 1\n-1\n"), |p| matches!(p, PfmProblem::BadMagic { .. })),
            (b"PF\n1".to_vec(), |p| matches!(p, PfmProblem::HeaderEnded { field: "width" })),
            (b"PF\n1 1\n".to_vec(), |p| matches!(p, PfmProblem::HeaderEnded { field: "scale" })),
            (with("PF\n0 1\n-1\n"), |p| matches!(p, PfmProblem::BadField { field: "width", .. })),
            (with("PF\n1 -3\n-1\n"), |p| matches!(p, PfmProblem::BadField { field: "height", .. })),
            (with("PF\n1 1\nabc\n"), |p| matches!(p, PfmProblem::BadField { field: "scale", .. })),
            (with("PF\n1 1\n0.0\n"), |p| matches!(p, PfmProblem::BadField { field: "scale", .. })),
            (with("PF\n1 1\nnan\n"), |p| matches!(p, PfmProblem::BadField { field: "scale", .. })),
        ];
        for (bytes, is_expected) in cases {
            let err = decode_pfm(&bytes).expect_err("malformed");
            assert!(is_expected(&err), "{:?} gave {err:?}", String::from_utf8_lossy(&bytes[..8.min(bytes.len())]));
        }
    }

    #[test]
    fn truncated_and_overlong_rasters_are_refused_with_sizes() {
        let mut bytes = b"PF\n2 2\n-1\n".to_vec();
        bytes.extend_from_slice(&[0u8; 47]);
        assert_eq!(
            decode_pfm(&bytes).expect_err("short"),
            PfmProblem::Truncated { expected_bytes: 48, found_bytes: 47 }
        );
        bytes.extend_from_slice(&[0u8; 2]);
        assert_eq!(
            decode_pfm(&bytes).expect_err("long"),
            PfmProblem::TrailingBytes { expected_bytes: 48, found_bytes: 49 }
        );
        // A huge size in the header is refused before anything is allocated for it.
        let huge = b"PF\n100000 100000\n-1\n\0\0\0\0".to_vec();
        assert!(matches!(decode_pfm(&huge), Err(PfmProblem::Truncated { .. })));
    }

    #[test]
    fn file_errors_name_the_file_and_the_reason() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("short.pfm");
        std::fs::write(&path, b"PF\n2 2\n-1\n\0\0").expect("write");
        let message = read_pfm(&path).expect_err("truncated").to_string();
        assert!(message.contains("short.pfm") && message.contains("truncated"), "{message}");
        let missing = read_pfm(&dir.path().join("nope.pfm")).expect_err("missing").to_string();
        assert!(missing.contains("nope.pfm") && missing.contains("cannot read"), "{missing}");
    }

    #[test]
    fn writing_bad_texels_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("bad.pfm");
        let image = HdrImage::new(1, 1, vec![[f32::NAN, 0.0, 0.0]]).expect("shape");
        let err = write_pfm(&path, &image).expect_err("NaN");
        assert!(err.to_string().contains("bad.pfm") && err.to_string().contains("NaN"), "{err}");
        assert!(!path.exists());
    }
}
