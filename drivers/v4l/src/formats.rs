//! Which V4L2 pixel formats (FourCCs) this driver delivers, as which vilcap format,
//! and which it refuses and why. One table each, so what is accepted is said once.
//!
//! Only formats whose bytes are the sensor's counts are taken: 8-bit samples, or
//! samples in 16-bit little-endian containers (V4L2's `Y10 `, `Y12 `, `Y16 `, `RG10`,
//! `RG12`, `RG16` are all that), so a frame needs no unpacking guesses and no colour
//! processing undone. A 12-bit sensor in a 16-bit container is `Mono16` with
//! `bit_depth` 12, as `FrameMeta` asks. YUV is matrixed from RGB and usually
//! gamma-encoded, MJPEG is lossy and tone-mapped: neither gives linear counts, so both
//! are refused for measurement with a typed error naming the reason.

use crate::convert::ConvertError;
use crate::error::{ioctl, V4lError};
use v4l::framesize::FrameSizeEnum;
use v4l::video::Capture;
use vilcap_api::PixelFormat;

/// One deliverable device format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FormatEntry {
    pub fourcc: [u8; 4],
    pub format: PixelFormat,
    /// Significant bits per sample.
    pub bit_depth: u32,
    /// Bytes per sample in the device's buffer (8-bit Bayer is 1, though vilcap's
    /// Bayer container is 16 bits).
    pub device_bytes: usize,
}

impl FormatEntry {
    pub fn bytes_per_sample(&self) -> usize {
        self.device_bytes
    }
    pub fn fourcc_name(&self) -> String {
        fourcc_name(self.fourcc)
    }
}

/// The formats this driver turns into linear frames, in order of preference within
/// one vilcap format: the deepest container first.
pub const ACCEPTED: &[FormatEntry] = &[
    FormatEntry { fourcc: *b"GREY", format: PixelFormat::Mono8, bit_depth: 8, device_bytes: 1 },
    FormatEntry { fourcc: *b"Y16 ", format: PixelFormat::Mono16, bit_depth: 16, device_bytes: 2 },
    FormatEntry { fourcc: *b"Y12 ", format: PixelFormat::Mono16, bit_depth: 12, device_bytes: 2 },
    FormatEntry { fourcc: *b"Y10 ", format: PixelFormat::Mono16, bit_depth: 10, device_bytes: 2 },
    FormatEntry { fourcc: *b"RG16", format: PixelFormat::BayerRggb16, bit_depth: 16, device_bytes: 2 },
    FormatEntry { fourcc: *b"RG12", format: PixelFormat::BayerRggb16, bit_depth: 12, device_bytes: 2 },
    FormatEntry { fourcc: *b"RG10", format: PixelFormat::BayerRggb16, bit_depth: 10, device_bytes: 2 },
    // 8-bit RGGB mosaic, widened into the 16-bit Bayer container.
    FormatEntry { fourcc: *b"RGGB", format: PixelFormat::BayerRggb16, bit_depth: 8, device_bytes: 1 },
];

/// Formats refused on purpose, with the reason a user is told.
pub const REFUSED: &[([u8; 4], &str)] = &[
    (*b"YUYV", "YUV 4:2:2 is matrixed from RGB and usually gamma-encoded, so its values are not linear sensor counts"),
    (*b"UYVY", "YUV 4:2:2 is matrixed from RGB and usually gamma-encoded, so its values are not linear sensor counts"),
    (*b"NV12", "YUV 4:2:0 is matrixed from RGB and usually gamma-encoded, so its values are not linear sensor counts"),
    (*b"MJPG", "MJPEG is lossy and tone-mapped, so its values are not sensor counts"),
    (*b"JPEG", "JPEG is lossy and tone-mapped, so its values are not sensor counts"),
    (*b"H264", "H.264 is lossy inter-frame compression, so its values are not sensor counts"),
    // V4L2_PIX_FMT_SBGGR8: the other Bayer order; taken as RGGB it would swap red and blue.
    (*b"BA81", "8-bit Bayer in BGGR order; vilcap's Bayer format is RGGB, and reading BGGR as RGGB would swap red and blue"),
    (*b"RGB3", "8-bit RGB is demosaiced and usually gamma-encoded by the device, so its values are not linear sensor counts"),
    (*b"BGR3", "8-bit RGB is demosaiced and usually gamma-encoded by the device, so its values are not linear sensor counts"),
    (*b"Y10P", "packed 10-bit (MIPI) samples are not unpacked by this driver; ask the device for unpacked Y10"),
    (*b"pRAA", "packed 10-bit (MIPI) Bayer is not unpacked by this driver; ask the device for RG10"),
];

/// A FourCC as text: its four characters when printable, else its hex code.
pub fn fourcc_name(fourcc: [u8; 4]) -> String {
    if fourcc.iter().all(|b| b.is_ascii_graphic() || *b == b' ') {
        fourcc.iter().map(|&b| b as char).collect()
    } else {
        format!("0x{:08x}", u32::from_le_bytes(fourcc))
    }
}

/// How this driver takes a device format: accepted (with its entry), or why not.
pub fn classify(fourcc: [u8; 4]) -> Result<FormatEntry, ConvertError> {
    if let Some(e) = ACCEPTED.iter().find(|e| e.fourcc == fourcc) {
        return Ok(*e);
    }
    match REFUSED.iter().find(|(f, _)| *f == fourcc) {
        Some((_, reason)) => Err(ConvertError::Refused { fourcc: fourcc_name(fourcc), reason: (*reason).into() }),
        None => Err(ConvertError::Unknown { fourcc: fourcc_name(fourcc) }),
    }
}

/// One frame size entry the device lists for a format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameSizes {
    Discrete { width: u32, height: u32 },
    Stepwise { min: (u32, u32), max: (u32, u32), step: (u32, u32) },
}

impl FrameSizes {
    pub fn contains(&self, width: u32, height: u32) -> bool {
        match *self {
            FrameSizes::Discrete { width: w, height: h } => (w, h) == (width, height),
            FrameSizes::Stepwise { min, max, step } => {
                let on_grid = |v: u32, lo: u32, hi: u32, s: u32| v >= lo && v <= hi && (v - lo).is_multiple_of(s.max(1));
                on_grid(width, min.0, max.0, step.0) && on_grid(height, min.1, max.1, step.1)
            }
        }
    }
    pub fn largest(&self) -> (u32, u32) {
        match *self {
            FrameSizes::Discrete { width, height } => (width, height),
            FrameSizes::Stepwise { max, .. } => max,
        }
    }
}

/// A format the device lists, with its frame sizes and how this driver takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceFormat {
    pub fourcc: [u8; 4],
    /// The driver's own description (e.g. "8-bit Greyscale").
    pub description: String,
    pub sizes: Vec<FrameSizes>,
    /// The table entry, or why the format is refused.
    pub taken: Result<FormatEntry, ConvertError>,
}

impl DeviceFormat {
    /// The largest listed size (by area).
    pub fn largest(&self) -> Option<(u32, u32)> {
        self.sizes.iter().map(FrameSizes::largest).max_by_key(|&(w, h)| w as u64 * h as u64)
    }
    pub fn offers(&self, width: u32, height: u32) -> bool {
        self.sizes.iter().any(|s| s.contains(width, height))
    }
}

/// The formats and frame sizes an open device lists (`VIDIOC_ENUM_FMT`,
/// `VIDIOC_ENUM_FRAMESIZES`).
pub fn query(device: &v4l::Device, name: &str) -> Result<Vec<DeviceFormat>, V4lError> {
    let descriptions = ioctl(name, "VIDIOC_ENUM_FMT", || device.enum_formats())?;
    let mut out = Vec::with_capacity(descriptions.len());
    for d in descriptions {
        let fourcc = d.fourcc.repr;
        // A device may list a format without sizes (EINVAL): it then has none we can check.
        let sizes = ioctl(name, "VIDIOC_ENUM_FRAMESIZES", || device.enum_framesizes(d.fourcc)).unwrap_or_default();
        let sizes = sizes
            .into_iter()
            .map(|s| match s.size {
                FrameSizeEnum::Discrete(d) => FrameSizes::Discrete { width: d.width, height: d.height },
                FrameSizeEnum::Stepwise(s) => FrameSizes::Stepwise {
                    min: (s.min_width, s.min_height),
                    max: (s.max_width, s.max_height),
                    step: (s.step_width, s.step_height),
                },
            })
            .collect();
        out.push(DeviceFormat { fourcc, description: d.description, sizes, taken: classify(fourcc) });
    }
    Ok(out)
}

/// The deliverable formats among a device's, best first per vilcap format (in the
/// table's order).
pub fn deliverable(formats: &[DeviceFormat]) -> Vec<(FormatEntry, &DeviceFormat)> {
    ACCEPTED
        .iter()
        .filter_map(|e| formats.iter().find(|f| f.fourcc == e.fourcc && f.taken.is_ok()).map(|f| (*e, f)))
        .collect()
}

/// The vilcap formats on offer, each once, best first.
pub fn vilcap_formats(formats: &[DeviceFormat]) -> Vec<PixelFormat> {
    let mut out: Vec<PixelFormat> = Vec::new();
    for (e, _) in deliverable(formats) {
        if !out.contains(&e.format) {
            out.push(e.format);
        }
    }
    out
}

/// What the device offers, for refusals: every format, and why the refused ones are.
pub fn offered(formats: &[DeviceFormat]) -> String {
    if formats.is_empty() {
        return "no formats".into();
    }
    formats
        .iter()
        .map(|f| match &f.taken {
            Ok(e) => format!("{} (as {})", fourcc_name(f.fourcc), e.format.name()),
            Err(why) => format!("{} ({why})", fourcc_name(f.fourcc)),
        })
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_accepted_fourcc_maps_to_its_format_and_depth() {
        let expect = [
            (*b"GREY", PixelFormat::Mono8, 8),
            (*b"Y16 ", PixelFormat::Mono16, 16),
            (*b"Y12 ", PixelFormat::Mono16, 12),
            (*b"Y10 ", PixelFormat::Mono16, 10),
            (*b"RGGB", PixelFormat::BayerRggb16, 8),
            (*b"RG16", PixelFormat::BayerRggb16, 16),
            (*b"RG12", PixelFormat::BayerRggb16, 12),
            (*b"RG10", PixelFormat::BayerRggb16, 10),
        ];
        assert_eq!(ACCEPTED.len(), expect.len());
        for (fourcc, format, depth) in expect {
            let e = classify(fourcc).unwrap();
            assert_eq!((e.format, e.bit_depth), (format, depth), "{}", fourcc_name(fourcc));
            assert!(e.bit_depth <= e.format.container_bits());
            assert_eq!(e.bytes_per_sample(), if depth == 8 { 1 } else { 2 });
        }
    }

    #[test]
    fn refusals_name_the_format_and_the_reason() {
        for (fourcc, why) in [(*b"YUYV", "gamma"), (*b"MJPG", "lossy"), (*b"BA81", "BGGR")] {
            match classify(fourcc) {
                Err(ConvertError::Refused { fourcc: name, reason }) => {
                    assert_eq!(name, fourcc_name(fourcc));
                    assert!(reason.contains(why), "{reason}");
                }
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(classify(*b"ABCD"), Err(ConvertError::Unknown { fourcc: "ABCD".into() }));
        assert!(ACCEPTED.iter().all(|e| !REFUSED.iter().any(|(f, _)| *f == e.fourcc)), "a FourCC in both tables");
    }

    #[test]
    fn unprintable_fourccs_are_named_by_their_code() {
        assert_eq!(fourcc_name(*b"Y16 "), "Y16 ");
        assert_eq!(fourcc_name([0, 1, 2, 3]), "0x03020100");
    }

    #[test]
    fn frame_sizes_are_checked_against_discrete_and_stepwise_lists() {
        let d = FrameSizes::Discrete { width: 640, height: 480 };
        assert!(d.contains(640, 480) && !d.contains(320, 240));
        let s = FrameSizes::Stepwise { min: (16, 16), max: (1920, 1080), step: (16, 8) };
        assert!(s.contains(16, 16) && s.contains(1920, 1080) && s.contains(320, 240));
        assert!(!s.contains(17, 16) && !s.contains(1936, 1080) && !s.contains(8, 8));
        let zero_step = FrameSizes::Stepwise { min: (8, 8), max: (64, 64), step: (0, 0) };
        assert!(zero_step.contains(9, 9), "a zero step (continuous) is any size");
        assert_eq!(s.largest(), (1920, 1080));
    }

    #[test]
    fn the_deepest_container_is_preferred_and_refused_formats_are_listed_with_reasons() {
        let f = |fourcc: [u8; 4]| DeviceFormat {
            fourcc,
            description: String::new(),
            sizes: vec![FrameSizes::Discrete { width: 4, height: 2 }, FrameSizes::Discrete { width: 8, height: 6 }],
            taken: classify(fourcc),
        };
        let formats = vec![f(*b"YUYV"), f(*b"Y10 "), f(*b"GREY"), f(*b"Y12 ")];
        let d = deliverable(&formats);
        assert_eq!(d.iter().map(|(e, _)| e.fourcc_name()).collect::<Vec<_>>(), ["GREY", "Y12 ", "Y10 "]);
        assert_eq!(vilcap_formats(&formats), vec![PixelFormat::Mono8, PixelFormat::Mono16]);
        assert_eq!(formats[1].largest(), Some((8, 6)));
        let text = offered(&formats);
        assert!(text.contains("YUYV (YUYV is refused") && text.contains("GREY (as mono8)"), "{text}");
    }
}
