//! Where a TIFF/DNG keeps its raw image, and whether the file is whole, found by walking
//! its directories (the entry tables only; the pixels are the `tiff` crate's job).
//!
//! Two things the `tiff` crate (0.10) cannot do are done here:
//! - it only decodes images of the main directory chain, while a DNG keeps its raw image
//!   in a SubIFD behind a preview in IFD0;
//! - it refuses PhotometricInterpretation 32803 (CFA) and 34892 (LinearRaw) outright,
//!   although their samples are plain grey or RGB samples as far as decoding goes.
//!
//! So the crate is handed the same bytes through [`Patched`], a reader that shows two
//! small changes: the header's first-directory offset pointing at the raw directory, and
//! that directory's photometric value read as BlackIsZero (CFA) or RGB (LinearRaw). The
//! real photometric is kept in [`RawLayout`] and decides the pixel format.
//!
//! The walk also checks that every directory, every out-of-line tag value and every
//! strip or tile of the raw image, and the Exif IFD, lies inside the file: a camera that writes the
//! directory first and the pixels after leaves, while writing, a file whose strips run
//! past its end, and that is how a half-written file is told from a damaged one.

use std::collections::HashSet;
use std::io::{self, Read, Seek, SeekFrom};

pub(crate) const PHOTOMETRIC_CFA: u16 = 32803;
pub(crate) const PHOTOMETRIC_LINEAR_RAW: u16 = 34892;

const TAG_NEW_SUBFILE_TYPE: u16 = 254;
const TAG_IMAGE_WIDTH: u16 = 256;
const TAG_PHOTOMETRIC: u16 = 262;
const TAG_STRIP_OFFSETS: u16 = 273;
const TAG_STRIP_BYTE_COUNTS: u16 = 279;
const TAG_TILE_OFFSETS: u16 = 324;
const TAG_TILE_BYTE_COUNTS: u16 = 325;
const TAG_SUB_IFDS: u16 = 330;
const TAG_EXIF_IFD: u16 = 34665;

/// Bounds on what a hostile or damaged file can make the walk do.
const MAX_DIRECTORIES: usize = 64;
const MAX_SUBIFD_DEPTH: usize = 2;

/// Why the walk stopped.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LayoutError {
    /// Something lies past the end of the file: still being written, or cut off.
    Truncated(String),
    /// The structure is wrong in a way no amount of waiting fixes.
    Malformed(String),
}

/// The raw image's directory and the patches that let the `tiff` crate decode it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RawLayout {
    pub photometric: u16,
    /// The raw image is in a SubIFD (a DNG behind its preview).
    pub in_sub_ifd: bool,
    pub patches: Vec<(usize, Vec<u8>)>,
}

#[derive(Debug, Clone)]
struct Directory {
    offset: u32,
    in_sub_ifd: bool,
    new_subfile_type: u32,
    width: u32,
    photometric: Option<u16>,
    /// Byte position of the photometric entry's value field, and its type.
    photometric_at: Option<(usize, u16)>,
    chunk_offsets: Vec<u64>,
    chunk_byte_counts: Vec<u64>,
}

struct Walker<'a> {
    data: &'a [u8],
    little_endian: bool,
    seen: HashSet<u32>,
    found: Vec<Directory>,
}

/// `Ok(None)` for BigTIFF, which no still camera writes: it goes to the `tiff` crate as it is.
pub(crate) fn walk(data: &[u8]) -> Result<Option<RawLayout>, LayoutError> {
    if data.len() < 8 {
        return Err(LayoutError::Truncated(format!("the 8-byte TIFF header is cut off at {} bytes", data.len())));
    }
    let little_endian = match &data[0..2] {
        b"II" => true,
        b"MM" => false,
        _ => return Err(LayoutError::Malformed("no TIFF byte-order mark".into())),
    };
    let mut w = Walker { data, little_endian, seen: HashSet::new(), found: Vec::new() };
    match w.u16_at(2)? {
        42 => {}
        43 => return Ok(None),
        other => return Err(LayoutError::Malformed(format!("TIFF version {other}, not 42"))),
    }
    let first = w.u32_at(4)?;
    w.chain(first, false, 0)?;
    let raw = choose_raw(&w.found).ok_or_else(|| LayoutError::Malformed("no image directory".into()))?.clone();
    w.check_chunks(&raw)?;

    let mut patches = Vec::new();
    if raw.offset != first {
        patches.push((4, w.encode_u32(raw.offset).to_vec()));
    }
    let photometric = raw.photometric.unwrap_or(1);
    let shown = match photometric {
        PHOTOMETRIC_CFA => Some(1),
        PHOTOMETRIC_LINEAR_RAW => Some(2),
        _ => None,
    };
    if let (Some(value), Some((at, typ))) = (shown, raw.photometric_at) {
        let bytes = if typ == 4 { w.encode_u32(value as u32).to_vec() } else { w.encode_u16(value).to_vec() };
        patches.push((at, bytes));
    }
    Ok(Some(RawLayout { photometric, in_sub_ifd: raw.in_sub_ifd, patches }))
}

/// The full-resolution image (NewSubfileType bit 0 clear), raw photometrics first, then
/// the widest: in a DNG that is the raw SubIFD, not the preview.
fn choose_raw(found: &[Directory]) -> Option<&Directory> {
    let is_raw = |d: &Directory| matches!(d.photometric, Some(PHOTOMETRIC_CFA | PHOTOMETRIC_LINEAR_RAW));
    found
        .iter()
        .filter(|d| d.new_subfile_type & 1 == 0)
        .max_by_key(|d| (is_raw(d), d.width, std::cmp::Reverse(d.offset)))
        .or_else(|| found.first())
}

impl Walker<'_> {
    fn chain(&mut self, mut offset: u32, in_sub_ifd: bool, depth: usize) -> Result<(), LayoutError> {
        while offset != 0 {
            let next = self.directory(offset, in_sub_ifd, depth, true)?;
            offset = next;
        }
        Ok(())
    }

    /// Reads one directory; returns the offset of the next in its chain.
    fn directory(&mut self, offset: u32, in_sub_ifd: bool, depth: usize, is_image: bool) -> Result<u32, LayoutError> {
        if !self.seen.insert(offset) {
            return Err(LayoutError::Malformed(format!("the directory at byte {offset} is linked twice (a loop)")));
        }
        if self.seen.len() > MAX_DIRECTORIES {
            return Err(LayoutError::Malformed(format!("more than {MAX_DIRECTORIES} directories")));
        }
        let at = offset as usize;
        let count = self
            .u16_at(at)
            .map_err(|_| self.past_end(format!("the directory at byte {offset}")))? as usize;
        let end = at + 2 + count * 12 + 4;
        if end > self.data.len() {
            return Err(self.past_end(format!("the directory at byte {offset} ({count} entries, to byte {end})")));
        }
        let mut dir = Directory {
            offset,
            in_sub_ifd,
            new_subfile_type: 0,
            width: 0,
            photometric: None,
            photometric_at: None,
            chunk_offsets: Vec::new(),
            chunk_byte_counts: Vec::new(),
        };
        let mut sub_ifds = Vec::new();
        let mut exif_ifd = None;
        for i in 0..count {
            let e = at + 2 + i * 12;
            let tag = self.u16_at(e)?;
            let typ = self.u16_at(e + 2)?;
            let n = self.u32_at(e + 4)? as u64;
            let Some(values) = self.values(tag, typ, n, e + 8)? else { continue };
            match tag {
                TAG_NEW_SUBFILE_TYPE => dir.new_subfile_type = values.first().copied().unwrap_or(0) as u32,
                TAG_IMAGE_WIDTH => dir.width = values.first().copied().unwrap_or(0) as u32,
                TAG_PHOTOMETRIC => {
                    dir.photometric = values.first().map(|&v| v as u16);
                    dir.photometric_at = Some((e + 8, typ));
                }
                TAG_STRIP_OFFSETS | TAG_TILE_OFFSETS => dir.chunk_offsets = values,
                TAG_STRIP_BYTE_COUNTS | TAG_TILE_BYTE_COUNTS => dir.chunk_byte_counts = values,
                TAG_SUB_IFDS => sub_ifds = values,
                TAG_EXIF_IFD => exif_ifd = values.first().map(|&v| v as u32),
                _ => {}
            }
        }
        let next = self.u32_at(at + 2 + count * 12)?;
        if is_image {
            self.found.push(dir);
        }
        // The Exif IFD is checked for completeness only: a half-written file must not
        // read as one without EXIF, which would be refused for good.
        if let Some(exif) = exif_ifd {
            self.directory(exif, in_sub_ifd, MAX_SUBIFD_DEPTH, false)?;
        }
        if depth < MAX_SUBIFD_DEPTH {
            for sub in sub_ifds {
                self.chain(sub as u32, true, depth + 1)?;
            }
        }
        Ok(next)
    }

    /// Checks an entry's value lies in the file; reads it when it is one the walk needs
    /// (integers only). `None` for types TIFF readers must skip.
    fn values(&self, tag: u16, typ: u16, n: u64, field_at: usize) -> Result<Option<Vec<u64>>, LayoutError> {
        let size: u64 = match typ {
            1 | 2 | 6 | 7 => 1,
            3 | 8 => 2,
            4 | 9 | 11 | 13 => 4,
            5 | 10 | 12 => 8,
            _ => return Ok(None),
        };
        let len = size.saturating_mul(n);
        let start = if len <= 4 { field_at as u64 } else { self.u32_at(field_at)? as u64 };
        let end = start.saturating_add(len);
        if end > self.data.len() as u64 {
            return Err(self.past_end(format!("the value of tag {tag} (bytes {start}..{end})")));
        }
        let wanted = matches!(
            tag,
            TAG_NEW_SUBFILE_TYPE
                | TAG_IMAGE_WIDTH
                | TAG_PHOTOMETRIC
                | TAG_STRIP_OFFSETS
                | TAG_STRIP_BYTE_COUNTS
                | TAG_TILE_OFFSETS
                | TAG_TILE_BYTE_COUNTS
                | TAG_SUB_IFDS
                | TAG_EXIF_IFD
        );
        if !wanted || !matches!(typ, 1 | 3 | 4 | 13) {
            return Ok(None);
        }
        let mut out = Vec::with_capacity(n.min(1 << 16) as usize);
        for k in 0..n {
            let p = (start + k * size) as usize;
            out.push(match size {
                1 => self.data[p] as u64,
                2 => self.u16_at(p)? as u64,
                _ => self.u32_at(p)? as u64,
            });
        }
        Ok(Some(out))
    }

    fn check_chunks(&self, dir: &Directory) -> Result<(), LayoutError> {
        if dir.chunk_offsets.is_empty() {
            return Err(LayoutError::Malformed(format!("the image directory at byte {} has no StripOffsets or TileOffsets", dir.offset)));
        }
        for (i, (&start, &len)) in dir.chunk_offsets.iter().zip(&dir.chunk_byte_counts).enumerate() {
            let end = start.saturating_add(len);
            if end > self.data.len() as u64 {
                return Err(self.past_end(format!("strip {i} of {} (bytes {start}..{end})", dir.chunk_offsets.len())));
            }
        }
        Ok(())
    }

    fn past_end(&self, what: String) -> LayoutError {
        LayoutError::Truncated(format!("{what} runs past the end of the file ({} bytes)", self.data.len()))
    }

    fn u16_at(&self, at: usize) -> Result<u16, LayoutError> {
        let b: [u8; 2] = self
            .data
            .get(at..at + 2)
            .and_then(|s| s.try_into().ok())
            .ok_or_else(|| self.past_end(format!("a 2-byte field at byte {at}")))?;
        Ok(if self.little_endian { u16::from_le_bytes(b) } else { u16::from_be_bytes(b) })
    }

    fn u32_at(&self, at: usize) -> Result<u32, LayoutError> {
        let b: [u8; 4] = self
            .data
            .get(at..at + 4)
            .and_then(|s| s.try_into().ok())
            .ok_or_else(|| self.past_end(format!("a 4-byte field at byte {at}")))?;
        Ok(if self.little_endian { u32::from_le_bytes(b) } else { u32::from_be_bytes(b) })
    }

    fn encode_u16(&self, v: u16) -> [u8; 2] {
        if self.little_endian { v.to_le_bytes() } else { v.to_be_bytes() }
    }

    fn encode_u32(&self, v: u32) -> [u8; 4] {
        if self.little_endian { v.to_le_bytes() } else { v.to_be_bytes() }
    }
}

/// The file's bytes as the `tiff` crate is to see them: the data with a few ranges
/// overwritten. Nothing is copied.
pub(crate) struct Patched<'a> {
    data: &'a [u8],
    patches: &'a [(usize, Vec<u8>)],
    pos: u64,
}

impl<'a> Patched<'a> {
    pub(crate) fn new(data: &'a [u8], patches: &'a [(usize, Vec<u8>)]) -> Self {
        Patched { data, patches, pos: 0 }
    }
}

impl Read for Patched<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let start = (self.pos as usize).min(self.data.len());
        let n = buf.len().min(self.data.len() - start);
        buf[..n].copy_from_slice(&self.data[start..start + n]);
        for (at, bytes) in self.patches {
            let (p0, p1) = (*at, at + bytes.len());
            let (lo, hi) = (p0.max(start), p1.min(start + n));
            if lo < hi {
                buf[lo - start..hi - start].copy_from_slice(&bytes[lo - p0..hi - p0]);
            }
        }
        self.pos += n as u64;
        Ok(n)
    }
}

impl Seek for Patched<'_> {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        let target = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::End(d) => (self.data.len() as u64).checked_add_signed(d),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        self.pos = target.ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "seek before the start"))?;
        Ok(self.pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_patched_reader_shows_the_patch_across_read_boundaries() {
        let data: Vec<u8> = (0..16).collect();
        let patches = vec![(5usize, vec![100u8, 101, 102])];
        let mut r = Patched::new(&data, &patches);
        let mut a = [0u8; 6];
        r.read_exact(&mut a).unwrap();
        assert_eq!(a, [0, 1, 2, 3, 4, 100]);
        let mut b = [0u8; 3];
        r.read_exact(&mut b).unwrap();
        assert_eq!(b, [101, 102, 8]);
        r.seek(SeekFrom::Start(0)).unwrap();
        let mut all = Vec::new();
        r.read_to_end(&mut all).unwrap();
        assert_eq!(&all[4..9], &[4, 100, 101, 102, 8]);
    }

    #[test]
    fn a_dngs_raw_subifd_is_chosen_over_its_preview_and_relabelled() {
        use crate::fixtures::{tiff_bytes, FixtureImage, TiffFixture};
        let f = |image| tiff_bytes(&TiffFixture { image, width: 8, height: 6, exif: None }).unwrap();
        let sub = walk(&f(FixtureImage::DngCfaInSubIfd14)).unwrap().unwrap();
        assert!(sub.in_sub_ifd);
        assert_eq!(sub.photometric, PHOTOMETRIC_CFA);
        // The header re-pointed at the raw directory, and its photometric shown as 1.
        assert_eq!(sub.patches.len(), 2);
        assert_eq!(sub.patches[0].0, 4);
        assert_eq!(sub.patches[1].1, 1u16.to_ne_bytes().to_vec());
        let ifd0 = walk(&f(FixtureImage::DngCfa12)).unwrap().unwrap();
        assert!(!ifd0.in_sub_ifd);
        assert_eq!(ifd0.patches.len(), 1, "only the photometric: the raw is IFD0");
        let plain = walk(&f(FixtureImage::Mono16)).unwrap().unwrap();
        assert_eq!((plain.photometric, plain.patches.len()), (1, 0));
    }

    #[test]
    fn garbage_and_short_headers_are_errors_not_panics() {
        assert!(matches!(walk(b"II*"), Err(LayoutError::Truncated(_))));
        assert!(matches!(walk(b"XX*\0\x08\0\0\0"), Err(LayoutError::Malformed(_))));
        // IFD offset far past the end.
        assert!(matches!(walk(b"II*\0\xff\xff\0\0"), Err(LayoutError::Truncated(_))));
        // A directory that links to itself.
        let mut looped = b"II*\0\x08\0\0\0".to_vec();
        looped.extend_from_slice(&[0, 0, 8, 0, 0, 0]);
        assert!(matches!(walk(&looped), Err(LayoutError::Malformed(m)) if m.contains("loop")));
    }
}
