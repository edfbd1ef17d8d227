//! A linear RGB image of any shape, as a probe file holds it before its layout is known:
//! row-major, **row 0 the top row of the picture** (EXR and Radiance HDR store it
//! first; PFM stores it last, and its reader turns it over). Every file reader of the
//! probe module returns one, and [`super::ProbeLayout`] turns it into the one
//! [`LatLongProbe`].

use super::error::{ProbeError, ProbeResult};
use super::latlong::LatLongProbe;
use super::texel_check::TexelReport;

#[derive(Debug, Clone, PartialEq)]
pub struct HdrImage {
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
}

impl HdrImage {
    /// `rgb` row-major, row 0 at the top; at least one pixel. Values are not checked.
    pub fn new(width: usize, height: usize, rgb: Vec<[f32; 3]>) -> ProbeResult<Self> {
        let shape_err = |reason: String| ProbeError::Shape { width, height, reason };
        if width == 0 || height == 0 {
            return Err(shape_err("an image needs at least one pixel".into()));
        }
        let needed = width.checked_mul(height).ok_or_else(|| shape_err("too many pixels".into()))?;
        if rgb.len() != needed {
            return Err(shape_err(format!("{} pixels given, {needed} needed", rgb.len())));
        }
        Ok(HdrImage { width, height, rgb })
    }

    /// The texels of a lat-long probe as an image (row 0 = zenith), for writing.
    pub fn from_probe(probe: &LatLongProbe) -> HdrImage {
        HdrImage { width: probe.width(), height: probe.height(), rgb: probe.rgb().to_vec() }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn rgb(&self) -> &[[f32; 3]] {
        &self.rgb
    }

    pub fn pixel(&self, row: usize, col: usize) -> Option<[f32; 3]> {
        if row < self.height && col < self.width {
            Some(self.rgb[row * self.width + col])
        } else {
            None
        }
    }

    /// NaN, infinite and negative values, positions in image rows (0 = top) and columns.
    pub fn texel_report(&self) -> TexelReport {
        TexelReport::scan(&self.rgb, self.width)
    }

    /// Zeroes every NaN, infinite and negative channel value, exactly as
    /// [`LatLongProbe::sanitize`] does, and says what was replaced.
    #[must_use = "the report says what was replaced; it must be shown, not dropped"]
    pub fn sanitize(&mut self) -> TexelReport {
        let report = self.texel_report();
        for value in self.rgb.iter_mut().flatten() {
            if !value.is_finite() || *value < 0.0 {
                *value = 0.0;
            }
        }
        report
    }

    /// The same pixels with the rows in the opposite order (PFM stores bottom-up).
    pub(crate) fn flipped_rows(&self) -> HdrImage {
        let rgb = self.rgb.chunks(self.width).rev().flatten().copied().collect();
        HdrImage { width: self.width, height: self.height, rgb }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_is_checked() {
        assert!(HdrImage::new(3, 2, vec![[0.0; 3]; 6]).is_ok());
        assert!(matches!(HdrImage::new(3, 2, vec![[0.0; 3]; 5]), Err(ProbeError::Shape { .. })));
        assert!(matches!(HdrImage::new(0, 2, vec![]), Err(ProbeError::Shape { .. })));
    }

    #[test]
    fn flipping_rows_twice_is_the_identity_and_once_swaps_top_and_bottom() {
        let rgb = (0..6).map(|i| [i as f32, 0.0, 0.0]).collect();
        let image = HdrImage::new(3, 2, rgb).expect("shape");
        let flipped = image.flipped_rows();
        assert_eq!(flipped.pixel(0, 0), Some([3.0, 0.0, 0.0]));
        assert_eq!(flipped.pixel(1, 2), Some([2.0, 0.0, 0.0]));
        assert_eq!(flipped.flipped_rows(), image);
    }

    #[test]
    fn sanitize_zeroes_what_the_report_counts() {
        let rgb = vec![[f32::NAN, 1.0, -2.0], [f32::INFINITY, 0.5, -0.0]];
        let mut image = HdrImage::new(2, 1, rgb).expect("shape");
        let report = image.sanitize();
        assert_eq!((report.nan_count, report.infinite_count, report.negative_count), (1, 1, 1));
        assert_eq!(image.rgb(), &[[0.0, 1.0, 0.0], [0.0, 0.5, -0.0]]);
        assert!(image.texel_report().is_clean());
    }
}
