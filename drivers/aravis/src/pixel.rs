//! Which GenICam (PFNC) pixel formats this driver delivers, as which vilcap format, and
//! how their bytes become samples.
//!
//! Only unpacked formats whose samples sit in 8- or 16-bit little-endian containers are
//! taken: the frame's samples are then the sensor's counts with no unpacking guesses.
//! A 12-bit sensor in a 16-bit container is `Mono16` with `bit_depth` 12, as
//! `FrameMeta` asks. Packed (`Mono12p`), 8-bit colour and YUV formats are refused.

use aravis::PixelFormat as Pfnc;
use vilcap_api::PixelFormat;

/// One deliverable device format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FormatEntry {
    pub pfnc: u32,
    pub genicam_name: &'static str,
    pub format: PixelFormat,
    /// Significant bits per sample.
    pub bit_depth: u32,
}

impl FormatEntry {
    pub fn bytes_per_sample(&self) -> usize {
        if self.format.container_bits() == 8 {
            1
        } else {
            2
        }
    }
}

/// PFNC RGB16 (three 16-bit samples per pixel); aravis names no constant for it.
const PFNC_RGB16: u32 = 0x0230_0033;

/// In order of preference within one vilcap format: the deepest container first.
pub const TABLE: &[FormatEntry] = &[
    FormatEntry { pfnc: Pfnc::MONO_8.raw(), genicam_name: "Mono8", format: PixelFormat::Mono8, bit_depth: 8 },
    FormatEntry { pfnc: Pfnc::MONO_16.raw(), genicam_name: "Mono16", format: PixelFormat::Mono16, bit_depth: 16 },
    FormatEntry { pfnc: Pfnc::MONO_14.raw(), genicam_name: "Mono14", format: PixelFormat::Mono16, bit_depth: 14 },
    FormatEntry { pfnc: Pfnc::MONO_12.raw(), genicam_name: "Mono12", format: PixelFormat::Mono16, bit_depth: 12 },
    FormatEntry { pfnc: Pfnc::MONO_10.raw(), genicam_name: "Mono10", format: PixelFormat::Mono16, bit_depth: 10 },
    FormatEntry {
        pfnc: Pfnc::BAYER_RG_16.raw(),
        genicam_name: "BayerRG16",
        format: PixelFormat::BayerRggb16,
        bit_depth: 16,
    },
    FormatEntry {
        pfnc: Pfnc::BAYER_RG_12.raw(),
        genicam_name: "BayerRG12",
        format: PixelFormat::BayerRggb16,
        bit_depth: 12,
    },
    FormatEntry {
        pfnc: Pfnc::BAYER_RG_10.raw(),
        genicam_name: "BayerRG10",
        format: PixelFormat::BayerRggb16,
        bit_depth: 10,
    },
    FormatEntry { pfnc: PFNC_RGB16, genicam_name: "RGB16", format: PixelFormat::Rgb16, bit_depth: 16 },
];

pub fn entry_for_pfnc(pfnc: u32) -> Option<FormatEntry> {
    TABLE.iter().copied().find(|e| e.pfnc == pfnc)
}

/// The device formats this driver can deliver, best first per vilcap format, in the
/// table's order.
pub fn deliverable(device_pfnc: &[u32]) -> Vec<FormatEntry> {
    TABLE.iter().copied().filter(|e| device_pfnc.contains(&e.pfnc)).collect()
}

/// The vilcap formats on offer, each once.
pub fn vilcap_formats(deliverable: &[FormatEntry]) -> Vec<PixelFormat> {
    let mut out: Vec<PixelFormat> = Vec::new();
    for e in deliverable {
        if !out.contains(&e.format) {
            out.push(e.format);
        }
    }
    out
}

/// The best device format for a vilcap format, if the device offers one.
pub fn choose(deliverable: &[FormatEntry], format: PixelFormat) -> Option<FormatEntry> {
    deliverable.iter().copied().find(|e| e.format == format)
}

/// A readable name for a device format, for messages.
pub fn pfnc_name(pfnc: u32) -> String {
    match entry_for_pfnc(pfnc) {
        Some(e) => e.genicam_name.to_string(),
        None => format!("PFNC 0x{pfnc:08x}"),
    }
}

/// The image bytes as samples: row-major, `channels` per pixel, little-endian 16-bit
/// containers (PFNC's byte order). `None` when the byte count does not match the
/// declared size, so a short frame can never pass as a whole one.
pub fn samples(entry: &FormatEntry, width: u32, height: u32, bytes: &[u8]) -> Option<Vec<u16>> {
    let n = (width as usize).checked_mul(height as usize)?.checked_mul(entry.format.channels())?;
    if bytes.len() != n.checked_mul(entry.bytes_per_sample())? {
        return None;
    }
    Some(if entry.bytes_per_sample() == 1 {
        bytes.iter().map(|&b| b as u16).collect()
    } else {
        bytes.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]])).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fake_cameras_formats_give_mono8_and_mono16_only() {
        // arv-fake-gv-camera-0.8 offers these (its GenICam file, 0.8.26).
        let fake = [
            Pfnc::BAYER_BG_8.raw(),
            Pfnc::BAYER_GB_8.raw(),
            Pfnc::BAYER_GR_8.raw(),
            Pfnc::BAYER_RG_8.raw(),
            Pfnc::MONO_8.raw(),
            Pfnc::RGB_8_PACKED.raw(),
            Pfnc::MONO_16.raw(),
        ];
        let d = deliverable(&fake);
        assert_eq!(vilcap_formats(&d), vec![PixelFormat::Mono8, PixelFormat::Mono16]);
        assert!(choose(&d, PixelFormat::BayerRggb16).is_none());
        assert!(choose(&d, PixelFormat::Rgb16).is_none());
    }

    #[test]
    fn the_deepest_container_wins_and_keeps_its_bit_depth() {
        let d = deliverable(&[Pfnc::MONO_10.raw(), Pfnc::MONO_12.raw()]);
        let e = choose(&d, PixelFormat::Mono16).unwrap();
        assert_eq!((e.genicam_name, e.bit_depth), ("Mono12", 12));
        let bayer = deliverable(&[Pfnc::BAYER_RG_16.raw()]);
        assert_eq!(choose(&bayer, PixelFormat::BayerRggb16).unwrap().bit_depth, 16);
    }

    #[test]
    fn samples_are_little_endian_and_short_data_is_refused() {
        let mono16 = entry_for_pfnc(Pfnc::MONO_16.raw()).unwrap();
        assert_eq!(samples(&mono16, 2, 1, &[0x34, 0x12, 0xff, 0x00]), Some(vec![0x1234, 0x00ff]));
        assert_eq!(samples(&mono16, 2, 1, &[0x34, 0x12, 0xff]), None);
        let mono8 = entry_for_pfnc(Pfnc::MONO_8.raw()).unwrap();
        assert_eq!(samples(&mono8, 3, 1, &[1, 2, 255]), Some(vec![1, 2, 255]));
        assert_eq!(samples(&mono8, 3, 2, &[1, 2, 255]), None);
        let rgb = entry_for_pfnc(PFNC_RGB16).unwrap();
        assert_eq!(samples(&rgb, 1, 1, &[1, 0, 2, 0, 3, 0]), Some(vec![1, 2, 3]));
    }

    #[test]
    fn unknown_formats_are_named_by_their_code() {
        assert_eq!(pfnc_name(Pfnc::MONO_8.raw()), "Mono8");
        assert_eq!(pfnc_name(Pfnc::BAYER_RG_8.raw()), "PFNC 0x01080009");
    }
}
