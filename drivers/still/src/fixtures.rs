//! Stills with real EXIF for tests and demos, written by the `tiff` crate's encoder (the
//! image directories, the Exif IFD, DNG's tags) and, for JPEG, the `image` crate's
//! encoder with an EXIF block from kamadak-exif's writer. The `vilcap-still-fixtures`
//! binary (`scripts/make-still-fixtures.sh`) writes [`write_fixture_set`]; the tests call
//! the same functions into a temporary folder, so no binary files are committed.
//!
//! Pixel values follow [`test_samples`], so a test can check every decoded sample.

use std::io::{Cursor, Seek, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;
use tiff::encoder::{colortype, DirectoryEncoder, Rational, TiffEncoder, TiffKindStandard};
use tiff::tags::Tag;

#[derive(Debug, Error)]
pub enum FixtureError {
    #[error("TIFF encoder: {0}")]
    Tiff(#[from] tiff::TiffError),
    #[error("EXIF writer: {0}")]
    Exif(#[from] exif::Error),
    #[error("JPEG encoder: {0}")]
    Jpeg(#[from] image::ImageError),
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("fixture layout: {0}")]
    Layout(String),
}

/// The EXIF a fixture carries; `None` fields are left out of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct FixtureExif {
    /// ExposureTime as the rational the camera writes.
    pub exposure: Option<(u32, u32)>,
    /// PhotographicSensitivity (ISOSpeedRatings).
    pub iso: Option<u16>,
    pub f_number: Option<(u32, u32)>,
    /// DateTimeOriginal, "YYYY:MM:DD HH:MM:SS".
    pub date_time_original: Option<String>,
    pub subsec_time_original: Option<String>,
    pub offset_time_original: Option<String>,
}

impl FixtureExif {
    /// A complete shot: exposure, ISO, f-number, time with subseconds.
    pub fn shot(exposure_secs: f64, iso: u16, f_number: f64, date_time: &str, subsec: &str) -> Self {
        FixtureExif {
            exposure: Some(exposure_rational(exposure_secs)),
            iso: Some(iso),
            f_number: Some(((f_number * 10.0).round() as u32, 10)),
            date_time_original: Some(date_time.into()),
            subsec_time_original: Some(subsec.into()),
            offset_time_original: None,
        }
    }
}

/// Seconds as a camera writes them: 1/N below a second when 1/N is exact in f64 terms
/// (so that reading back gives the same number), microseconds otherwise.
pub fn exposure_rational(secs: f64) -> (u32, u32) {
    if secs > 0.0 && secs < 1.0 {
        let d = (1.0 / secs).round();
        if d >= 1.0 && d <= u32::MAX as f64 && 1.0 / d == secs {
            return (1, d as u32);
        }
    }
    ((secs * 1e6).round().clamp(0.0, u32::MAX as f64) as u32, 1_000_000)
}

/// The image a TIFF fixture holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixtureImage {
    Mono8,
    Mono16,
    Rgb8,
    Rgb16,
    /// DNG-like: RGGB CFA, 12-bit (WhiteLevel 4095), BlackLevel 64, in IFD0, directory
    /// written before the pixels as cameras do (a cut-off copy keeps its directory).
    DngCfa12,
    /// DNG-like: an 8-bit RGB preview in IFD0 and the raw, RGGB 14-bit (WhiteLevel 16383,
    /// BlackLevel 512), in a SubIFD, as real DNGs are laid out.
    DngCfaInSubIfd14,
}

impl FixtureImage {
    pub fn channels(self) -> usize {
        match self {
            FixtureImage::Rgb8 | FixtureImage::Rgb16 => 3,
            _ => 1,
        }
    }
    /// Significant bits of the samples written.
    pub fn bits(self) -> u32 {
        match self {
            FixtureImage::Mono8 | FixtureImage::Rgb8 => 8,
            FixtureImage::Mono16 | FixtureImage::Rgb16 => 16,
            FixtureImage::DngCfa12 => 12,
            FixtureImage::DngCfaInSubIfd14 => 14,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct TiffFixture {
    pub image: FixtureImage,
    pub width: u32,
    pub height: u32,
    pub exif: Option<FixtureExif>,
}

/// Deterministic samples, row-major, `channels` per pixel, below `2^bits`.
pub fn test_samples(width: u32, height: u32, channels: usize, bits: u32) -> Vec<u16> {
    let modulus = 1u64 << bits;
    let mut out = Vec::with_capacity(width as usize * height as usize * channels);
    for y in 0..height as u64 {
        for x in 0..width as u64 {
            for c in 0..channels as u64 {
                out.push((((x * 37 + y * 101 + c * 1009) * 7919 + 13) % modulus) as u16);
            }
        }
    }
    out
}

/// The samples a fixture's main (raw) image holds.
pub fn fixture_samples(f: &TiffFixture) -> Vec<u16> {
    test_samples(f.width, f.height, f.image.channels(), f.image.bits())
}

pub fn tiff_bytes(f: &TiffFixture) -> Result<Vec<u8>, FixtureError> {
    let samples = fixture_samples(f);
    let mut cursor = Cursor::new(Vec::new());
    let mut tail: Option<(u64, Vec<u8>)> = None;
    {
        let mut enc = TiffEncoder::new(&mut cursor)?;
        let exif_at = f.exif.as_ref().map(|e| write_exif_ifd(&mut enc, e)).transpose()?;
        let narrow = || samples.iter().map(|&v| v as u8).collect::<Vec<u8>>();
        match f.image {
            FixtureImage::Mono8 => {
                let mut img = enc.new_image::<colortype::Gray8>(f.width, f.height)?;
                common_tags(img.encoder(), exif_at)?;
                img.write_data(&narrow())?;
            }
            FixtureImage::Mono16 => {
                let mut img = enc.new_image::<colortype::Gray16>(f.width, f.height)?;
                common_tags(img.encoder(), exif_at)?;
                img.write_data(&samples)?;
            }
            FixtureImage::Rgb8 => {
                let mut img = enc.new_image::<colortype::RGB8>(f.width, f.height)?;
                common_tags(img.encoder(), exif_at)?;
                img.write_data(&narrow())?;
            }
            FixtureImage::Rgb16 => {
                let mut img = enc.new_image::<colortype::RGB16>(f.width, f.height)?;
                common_tags(img.encoder(), exif_at)?;
                img.write_data(&samples)?;
            }
            FixtureImage::DngCfa12 => {
                let mut dir = enc.image_directory()?;
                let entries = common_tags(&mut dir, exif_at)? + dng_tags(&mut dir, 0, 4095, 64)? + raw_image_tags(&mut dir, f.width, f.height)?;
                tail = Some(directory_first(dir, entries, &samples)?);
            }
            FixtureImage::DngCfaInSubIfd14 => {
                let mut raw = enc.extra_directory()?;
                let data_at = raw.write_data(&samples[..])?;
                raw_image_tags(&mut raw, f.width, f.height)?;
                dng_tags(&mut raw, 0, 16383, 512)?;
                raw.write_tag(Tag::StripOffsets, u32::try_from(data_at).map_err(|_| FixtureError::Layout("offset above 4 GiB".into()))?)?;
                let raw_at = raw.finish_with_offsets()?.offset;
                let (pw, ph) = (f.width.div_ceil(4).max(1), f.height.div_ceil(4).max(1));
                let preview: Vec<u8> = test_samples(pw, ph, 3, 8).into_iter().map(|v| v as u8).collect();
                let mut img = enc.new_image::<colortype::RGB8>(pw, ph)?;
                common_tags(img.encoder(), exif_at)?;
                img.encoder().write_tag(Tag::NewSubfileType, 1u32)?;
                img.encoder().write_tag(Tag::SubIfd, raw_at)?;
                img.encoder().write_tag(Tag::Unknown(TAG_DNG_VERSION), &[1u8, 4, 0, 0][..])?;
                img.write_data(&preview)?;
            }
        }
    }
    let mut bytes = cursor.into_inner();
    if let Some((at, pixels)) = tail {
        if bytes.len() as u64 != at {
            return Err(FixtureError::Layout(format!("pixels predicted at byte {at}, the file ends at {}", bytes.len())));
        }
        bytes.extend_from_slice(&pixels);
    }
    Ok(bytes)
}

const TAG_EXPOSURE_TIME: u16 = 33434;
const TAG_F_NUMBER: u16 = 33437;
const TAG_ISO: u16 = 34855;
const TAG_EXIF_VERSION: u16 = 36864;
const TAG_DATE_TIME_ORIGINAL: u16 = 36867;
const TAG_OFFSET_TIME_ORIGINAL: u16 = 36881;
const TAG_SUBSEC_TIME_ORIGINAL: u16 = 37521;
const TAG_CFA_REPEAT_PATTERN_DIM: u16 = 33421;
const TAG_CFA_PATTERN: u16 = 33422;
const TAG_DNG_VERSION: u16 = 50706;
const TAG_UNIQUE_CAMERA_MODEL: u16 = 50708;
const TAG_BLACK_LEVEL: u16 = 50714;
const TAG_WHITE_LEVEL: u16 = 50717;

/// The Exif IFD, written before the image directory that points at it.
fn write_exif_ifd<W: Write + Seek>(enc: &mut TiffEncoder<W>, e: &FixtureExif) -> Result<u32, FixtureError> {
    let mut d = enc.extra_directory()?;
    // Always present, so the directory is never empty.
    d.write_tag(Tag::Unknown(TAG_EXIF_VERSION), &b"0231"[..])?;
    if let Some((n, den)) = e.exposure {
        d.write_tag(Tag::Unknown(TAG_EXPOSURE_TIME), Rational { n, d: den })?;
    }
    if let Some((n, den)) = e.f_number {
        d.write_tag(Tag::Unknown(TAG_F_NUMBER), Rational { n, d: den })?;
    }
    if let Some(iso) = e.iso {
        d.write_tag(Tag::Unknown(TAG_ISO), iso)?;
    }
    if let Some(t) = &e.date_time_original {
        d.write_tag(Tag::Unknown(TAG_DATE_TIME_ORIGINAL), t.as_str())?;
    }
    if let Some(t) = &e.offset_time_original {
        d.write_tag(Tag::Unknown(TAG_OFFSET_TIME_ORIGINAL), t.as_str())?;
    }
    if let Some(t) = &e.subsec_time_original {
        d.write_tag(Tag::Unknown(TAG_SUBSEC_TIME_ORIGINAL), t.as_str())?;
    }
    Ok(d.finish_with_offsets()?.offset)
}

type Dir<'a, W> = DirectoryEncoder<'a, W, TiffKindStandard>;

/// Returns the number of entries written (for [`directory_first`]).
fn common_tags<W: Write + Seek>(d: &mut Dir<'_, W>, exif_at: Option<u32>) -> Result<usize, FixtureError> {
    d.write_tag(Tag::Make, "vilcap")?;
    d.write_tag(Tag::Model, "still fixture")?;
    if let Some(at) = exif_at {
        d.write_tag(Tag::ExifDirectory, at)?;
    }
    Ok(2 + usize::from(exif_at.is_some()))
}

fn dng_tags<W: Write + Seek>(d: &mut Dir<'_, W>, subfile: u32, white: u16, black: u16) -> Result<usize, FixtureError> {
    d.write_tag(Tag::NewSubfileType, subfile)?;
    d.write_tag(Tag::PhotometricInterpretation, 32803u16)?;
    d.write_tag(Tag::Unknown(TAG_CFA_REPEAT_PATTERN_DIM), &[2u16, 2][..])?;
    d.write_tag(Tag::Unknown(TAG_CFA_PATTERN), &[0u8, 1, 1, 2][..])?;
    d.write_tag(Tag::Unknown(TAG_DNG_VERSION), &[1u8, 4, 0, 0][..])?;
    d.write_tag(Tag::Unknown(TAG_UNIQUE_CAMERA_MODEL), "vilcap still fixture")?;
    d.write_tag(Tag::Unknown(TAG_WHITE_LEVEL), white)?;
    d.write_tag(Tag::Unknown(TAG_BLACK_LEVEL), black)?;
    Ok(8)
}

/// The tags of an uncompressed one-strip 16-bit mono image, but StripOffsets.
fn raw_image_tags<W: Write + Seek>(d: &mut Dir<'_, W>, width: u32, height: u32) -> Result<usize, FixtureError> {
    d.write_tag(Tag::ImageWidth, width)?;
    d.write_tag(Tag::ImageLength, height)?;
    d.write_tag(Tag::BitsPerSample, 16u16)?;
    d.write_tag(Tag::Compression, 1u16)?;
    d.write_tag(Tag::SamplesPerPixel, 1u16)?;
    d.write_tag(Tag::RowsPerStrip, height)?;
    d.write_tag(Tag::StripByteCounts, width * height * 2)?;
    d.write_tag(Tag::PlanarConfiguration, 1u16)?;
    Ok(8)
}

/// Finishes a directory whose one strip follows it: the strip's offset is where the
/// directory ends (count, 12 bytes an entry, next-IFD link), since every out-of-line
/// value was written before it. `entries` counts those written, StripOffsets is added.
/// Returns that offset and the pixel bytes to append; the caller checks the file
/// indeed ends there.
fn directory_first<W: Write + Seek>(mut d: Dir<'_, W>, entries: usize, samples: &[u16]) -> Result<(u64, Vec<u8>), FixtureError> {
    let mut here = d.write_data(&[0u8; 0][..])?;
    if here % 2 == 1 {
        // TIFF wants directories on a word boundary.
        here = d.write_data(&[0u8][..])? + 1;
    }
    let at = here + 2 + 12 * (entries as u64 + 1) + 4;
    d.write_tag(Tag::StripOffsets, u32::try_from(at).map_err(|_| FixtureError::Layout("offset above 4 GiB".into()))?)?;
    d.finish()?;
    // The encoder writes in the machine's byte order and says so in the header.
    let pixels: Vec<u8> = samples.iter().flat_map(|v| v.to_ne_bytes()).collect();
    Ok((at, pixels))
}

/// A JPEG (RGB, quality 90) with the given EXIF in its APP1 segment.
pub fn jpeg_bytes(width: u32, height: u32, exif: Option<&FixtureExif>) -> Result<Vec<u8>, FixtureError> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = test_samples(width, height, 3, 8).into_iter().map(|v| v as u8).collect();
    let mut out = Vec::new();
    let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90);
    if let Some(e) = exif {
        let blob = exif_blob(e)?;
        enc.set_exif_metadata(blob).map_err(|u| FixtureError::Layout(format!("JPEG encoder refused EXIF: {u}")))?;
    }
    enc.write_image(&rgb, width, height, image::ExtendedColorType::Rgb8)?;
    Ok(out)
}

/// A TIFF-structured EXIF block (as JPEG's APP1 holds after "Exif\0\0"), by kamadak-exif.
fn exif_blob(e: &FixtureExif) -> Result<Vec<u8>, FixtureError> {
    use exif::{Field, In, Tag as T, Value};
    let mut fields = vec![Field { tag: T::ExifVersion, ifd_num: In::PRIMARY, value: Value::Undefined(b"0231".to_vec(), 0) }];
    let rational = |(num, denom): (u32, u32)| Value::Rational(vec![exif::Rational { num, denom }]);
    let ascii = |s: &str| Value::Ascii(vec![s.as_bytes().to_vec()]);
    if let Some(x) = e.exposure {
        fields.push(Field { tag: T::ExposureTime, ifd_num: In::PRIMARY, value: rational(x) });
    }
    if let Some(x) = e.f_number {
        fields.push(Field { tag: T::FNumber, ifd_num: In::PRIMARY, value: rational(x) });
    }
    if let Some(iso) = e.iso {
        fields.push(Field { tag: T::PhotographicSensitivity, ifd_num: In::PRIMARY, value: Value::Short(vec![iso]) });
    }
    if let Some(t) = &e.date_time_original {
        fields.push(Field { tag: T::DateTimeOriginal, ifd_num: In::PRIMARY, value: ascii(t) });
    }
    if let Some(t) = &e.subsec_time_original {
        fields.push(Field { tag: T::SubSecTimeOriginal, ifd_num: In::PRIMARY, value: ascii(t) });
    }
    if let Some(t) = &e.offset_time_original {
        fields.push(Field { tag: T::OffsetTimeOriginal, ifd_num: In::PRIMARY, value: ascii(t) });
    }
    let mut writer = exif::experimental::Writer::new();
    for f in &fields {
        writer.push_field(f);
    }
    let mut buf = Cursor::new(Vec::new());
    writer.write(&mut buf, true)?;
    Ok(buf.into_inner())
}

/// The first `keep` bytes: a file as a reader finds it while it is being written.
pub fn cut_short(bytes: &[u8], keep: usize) -> Vec<u8> {
    bytes[..keep.min(bytes.len())].to_vec()
}

pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), FixtureError> {
    std::fs::write(path, bytes).map_err(|e| FixtureError::Io { path: path.into(), message: e.to_string() })
}

/// The bracketed sequence the set holds: (exposure, ISO, DateTimeOriginal, SubSec).
pub const SEQUENCE: &[(f64, u16, &str, &str)] = &[
    (1.0 / 250.0, 100, "2024:05:01 10:00:00", "100"),
    (1.0 / 125.0, 100, "2024:05:01 10:00:01", "100"),
    (1.0 / 60.0, 100, "2024:05:01 10:00:02", "100"),
    (1.0 / 30.0, 100, "2024:05:01 10:00:03", "100"),
];

/// Writes the named fixture set into `dir` (created if missing); returns what it wrote.
pub fn write_fixture_set(dir: &Path) -> Result<Vec<PathBuf>, FixtureError> {
    std::fs::create_dir_all(dir.join("sequence")).map_err(|e| FixtureError::Io { path: dir.into(), message: e.to_string() })?;
    let shot = FixtureExif {
        offset_time_original: Some("+02:00".into()),
        ..FixtureExif::shot(1.0 / 125.0, 200, 8.0, "2024:05:01 10:00:00", "125")
    };
    let tiff = |image, exif: Option<FixtureExif>| TiffFixture { image, width: 32, height: 24, exif };
    let mut written = Vec::new();
    let mut put = |name: &str, bytes: Vec<u8>| -> Result<(), FixtureError> {
        let path = dir.join(name);
        write_file(&path, &bytes)?;
        written.push(path);
        Ok(())
    };
    put("mono8.tif", tiff_bytes(&tiff(FixtureImage::Mono8, Some(shot.clone())))?)?;
    put("mono16.tif", tiff_bytes(&tiff(FixtureImage::Mono16, Some(shot.clone())))?)?;
    put("rgb8.tif", tiff_bytes(&tiff(FixtureImage::Rgb8, Some(shot.clone())))?)?;
    put("rgb16.tif", tiff_bytes(&tiff(FixtureImage::Rgb16, Some(shot.clone())))?)?;
    let cfa12 = tiff_bytes(&tiff(FixtureImage::DngCfa12, Some(shot.clone())))?;
    put("cfa12.dng", cfa12.clone())?;
    put("cfa14-subifd.dng", tiff_bytes(&tiff(FixtureImage::DngCfaInSubIfd14, Some(shot.clone())))?)?;
    put("photo.jpg", jpeg_bytes(32, 24, Some(&shot))?)?;
    put("no-exif.tif", tiff_bytes(&tiff(FixtureImage::Mono16, None))?)?;
    put("no-exif.jpg", jpeg_bytes(32, 24, None)?)?;
    // Half-written: the directory is there, the strip runs past the end.
    put("half-written-strip.dng", cut_short(&cfa12, cfa12.len() - 100))?;
    for (i, &(exposure, iso, time, subsec)) in SEQUENCE.iter().enumerate() {
        let exif = FixtureExif::shot(exposure, iso, 8.0, time, subsec);
        put(&format!("sequence/step_{i:03}.dng"), tiff_bytes(&tiff(FixtureImage::DngCfa12, Some(exif)))?)?;
    }
    Ok(written)
}
