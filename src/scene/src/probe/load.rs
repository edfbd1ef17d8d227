//! The one probe loader: any file format (EXR, Radiance HDR, PFM), any layout
//! (layout.rs), into the one lat-long probe, with bad texels reported and zeroed.

use std::path::Path;

use super::exr_image::read_exr_image;
use super::file_error::{ProbeFileError, ProbeFileResult};
use super::hdr_image::HdrImage;
use super::latlong::LatLongProbe;
use super::layout::ProbeLayout;
use super::pfm_io::read_pfm;
use super::radiance_io::read_radiance_hdr;
use super::texel_check::TexelReport;

/// A probe file format, chosen by the file's extension (case-insensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProbeFormat {
    /// `.exr`
    Exr,
    /// `.hdr`, `.pic`, `.rgbe`: Radiance RGBE.
    RadianceHdr,
    /// `.pfm`: Portable Float Map.
    Pfm,
}

impl ProbeFormat {
    pub fn from_path(path: &Path) -> Option<ProbeFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "exr" => Some(ProbeFormat::Exr),
            "hdr" | "pic" | "rgbe" => Some(ProbeFormat::RadianceHdr),
            "pfm" => Some(ProbeFormat::Pfm),
            _ => None,
        }
    }
}

/// The picture in a probe file, row 0 at the top, values unchecked.
pub fn read_probe_image(path: &Path) -> ProbeFileResult<HdrImage> {
    match ProbeFormat::from_path(path) {
        Some(ProbeFormat::Exr) => Ok(read_exr_image(path)?),
        Some(ProbeFormat::RadianceHdr) => read_radiance_hdr(path),
        Some(ProbeFormat::Pfm) => read_pfm(path),
        None => Err(ProbeFileError::UnknownFormat {
            path: path.to_path_buf(),
            reason: "unknown probe format: the extension must be .exr, .hdr (.pic, .rgbe) or .pfm".into(),
        }),
    }
}

/// Loads a probe file as a lat-long probe in the convention of convention.rs.
///
/// - `layout`: `None` detects it from the image's shape (2:1 lat-long, 1:1 angular
///   map, 3:4 vertical cross, 4:3 horizontal cross); `Some` requires the shape to fit.
/// - `latlong_width_px`: the width of the result (even, ≥ 2; height = width / 2);
///   `None` keeps about the file's resolution
///   ([`ProbeLayout::natural_latlong_width`]). A lat-long file at its own width is
///   passed through texel for texel; anything else is resampled (resample.rs).
///
/// NaN, infinite and negative values of the file are counted in the returned
/// [`TexelReport`] (positions are the file's rows from the top and columns) and set to
/// 0 before resampling, exactly as [`LatLongProbe::sanitize`] does, so the probe is
/// always clean. The caller must show a report that is not clean.
///
/// The probe is not rotated: a user's rotation of the environment is an
/// [`super::EnvRotation`] (e.g. [`super::EnvRotation::from_yaw_pitch_roll_deg`]).
pub fn load_probe(
    path: &Path,
    layout: Option<ProbeLayout>,
    latlong_width_px: Option<usize>,
) -> ProbeFileResult<(LatLongProbe, TexelReport)> {
    let mut image = read_probe_image(path)?;
    let (width, height) = (image.width(), image.height());
    let layout_err = |layout: Option<ProbeLayout>, reason: String| ProbeFileError::Layout {
        path: path.to_path_buf(),
        layout,
        reason,
    };
    let layout = match layout {
        Some(layout) => {
            layout.check_shape(width, height).map_err(|e| {
                layout_err(Some(layout), format!("{width}x{height} cannot be a {layout}: {e}"))
            })?;
            layout
        }
        None => ProbeLayout::detect(width, height).ok_or_else(|| {
            layout_err(
                None,
                format!(
                    "{width}x{height} fits no probe layout (lat-long 2:1, angular map 1:1, \
                     vertical cross 3:4, horizontal cross 4:3)"
                ),
            )
        })?,
    };
    let report = image.sanitize();
    let width_px = latlong_width_px.unwrap_or_else(|| layout.natural_latlong_width(width, height));
    let probe = layout.to_latlong(&image, width_px)?;
    Ok((probe, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::pfm_io::write_pfm;
    use crate::probe::radiance_io::write_radiance_hdr;
    use crate::probe::texel_check::TexelPosition;
    use crate::probe::{texel_direction, write_probe_exr, ExrPrecision};

    fn smooth_latlong(width: usize) -> LatLongProbe {
        LatLongProbe::from_fn(width, width / 2, |d| [1.0 + d[0], 2.0 + d[2], 0.5 + 0.25 * d[1]]).expect("shape")
    }

    #[test]
    fn the_three_formats_load_the_same_latlong_probe() {
        let dir = tempfile::tempdir().expect("tempdir");
        let probe = smooth_latlong(32);
        let exr = dir.path().join("p.EXR");
        let pfm = dir.path().join("p.pfm");
        let hdr = dir.path().join("p.hdr");
        write_probe_exr(&exr, &probe, ExrPrecision::F32).expect("exr");
        write_pfm(&pfm, &HdrImage::from_probe(&probe)).expect("pfm");
        write_radiance_hdr(&hdr, &HdrImage::from_probe(&probe)).expect("hdr");
        for path in [&exr, &pfm] {
            let (got, report) = load_probe(path, None, None).expect("load");
            assert!(report.is_clean());
            assert_eq!(got, probe, "{} must be texel for texel", path.display());
        }
        let (got, _) = load_probe(&hdr, Some(ProbeLayout::LatLong), None).expect("load");
        for (a, b) in got.rgb().iter().zip(probe.rgb()) {
            assert!((0..3).all(|c| (a[c] - b[c]).abs() <= b[0].max(b[1]).max(b[2]) / 128.0), "{a:?} {b:?}");
        }
    }

    #[test]
    fn bad_values_are_reported_and_zeroed_never_passed_on() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("bad.pfm");
        // write_pfm refuses bad values, so the file is made by hand (PF, little-endian).
        let (w, h) = (8, 4);
        let mut top_down = vec![[1.0f32; 3]; w * h];
        top_down[w + 2] = [f32::NAN, 1.0, 1.0];
        top_down[2 * w + 5] = [1.0, -3.0, f32::INFINITY];
        let mut bytes = format!("PF\n{w} {h}\n-1\n").into_bytes();
        for row in top_down.chunks(w).rev() {
            for v in row.iter().flatten() {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        std::fs::write(&path, bytes).expect("write");
        for width in [None, Some(16)] {
            let (probe, report) = load_probe(&path, None, width).expect("load");
            assert_eq!((report.nan_count, report.infinite_count, report.negative_count), (1, 1, 1));
            assert_eq!(report.first_nan, Some(TexelPosition { row: 1, col: 2, channel: 0 }));
            assert_eq!(report.first_negative, Some(TexelPosition { row: 2, col: 5, channel: 1 }));
            assert!(probe.texel_report().is_clean(), "width {width:?}");
        }
        let (probe, _) = load_probe(&path, None, None).expect("load");
        assert_eq!(probe.texel(1, 2), Some([0.0, 1.0, 1.0]));
        assert_eq!(probe.texel(2, 5), Some([1.0, 0.0, 0.0]));
    }

    #[test]
    fn layouts_are_detected_or_refused_naming_the_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let odd = dir.path().join("odd.pfm");
        write_pfm(&odd, &HdrImage::new(5, 3, vec![[1.0; 3]; 15]).expect("shape")).expect("write");
        let message = load_probe(&odd, None, None).expect_err("no layout").to_string();
        assert!(message.contains("odd.pfm") && message.contains("5x3 fits no probe layout"), "{message}");

        let square = dir.path().join("square.pfm");
        write_pfm(&square, &HdrImage::new(16, 16, vec![[2.0; 3]; 256]).expect("shape")).expect("write");
        let err = load_probe(&square, Some(ProbeLayout::LatLong), None).expect_err("not 2:1");
        assert!(matches!(err, ProbeFileError::Layout { layout: Some(ProbeLayout::LatLong), .. }), "{err}");
        assert!(err.to_string().contains("square.pfm"), "{err}");
        // Auto: a square is an angular map; a constant one stays constant.
        let (probe, _) = load_probe(&square, None, Some(8)).expect("angular");
        assert_eq!((probe.width(), probe.height()), (8, 4));
        assert!(probe.rgb().iter().all(|t| *t == [2.0; 3]), "{:?}", probe.rgb());

        let unknown = dir.path().join("probe.png");
        std::fs::write(&unknown, b"x").expect("write");
        let message = load_probe(&unknown, None, None).expect_err("png").to_string();
        assert!(message.contains("probe.png") && message.contains("extension"), "{message}");
        let err = load_probe(&square, None, Some(7)).expect_err("odd width");
        assert!(err.to_string().contains("even"), "{err}");
    }

    #[test]
    fn an_angular_exr_loads_with_forward_at_the_latlong_centre() {
        // An EXR angular map written by the exr crate: bright only near the picture's
        // centre, so the probe must be bright toward +x (u = 0.5, v = 0.5) only.
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("angular.exr");
        let n = 64;
        exr::prelude::write_rgb_file(&path, n, n, |x, y| {
            let (a, b) = (x as f32 + 0.5 - n as f32 / 2.0, y as f32 + 0.5 - n as f32 / 2.0);
            let bright = if a * a + b * b < 16.0 { 100.0 } else { 0.0 };
            (bright, bright, bright)
        })
        .expect("exr writes it");
        let (probe, report) = load_probe(&path, None, Some(32)).expect("load");
        assert!(report.is_clean());
        let (mut best, mut best_value) = ((0, 0), 0.0f32);
        for row in 0..16 {
            for col in 0..32 {
                let v = probe.texel(row, col).expect("texel")[0];
                if v > best_value {
                    (best, best_value) = ((row, col), v);
                }
            }
        }
        let d = texel_direction(best.0, best.1, 32, 16);
        assert!(d[0] > 0.9, "brightest texel {best:?} looks along {d:?}, not +x");
    }
}
