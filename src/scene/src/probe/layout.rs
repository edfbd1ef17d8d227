//! How a probe file's picture maps to directions, for every layout a probe may come
//! in. All of them are turned into the one [`super::LatLongProbe`] (resample.rs), so
//! the rest of vilcap sees one probe type in one convention (convention.rs).
//!
//! An image point is (s, t) ∈ [0, 1]²: s = x / width to the right, t = y / height
//! downward (row 0 at the top); pixel (row, col) covers s ∈ [col/w, (col+1)/w),
//! t ∈ [row/h, (row+1)/h). Directions are in the probe frame `P`.
//!
//! - [`ProbeLayout::LatLong`]: (s, t) = (u, v) of convention.rs, 2:1.
//! - [`ProbeLayout::Angular`]: Debevec's angular map, square (angular_map.rs).
//! - [`ProbeLayout::CubeVerticalCross`] (3:4) and [`ProbeLayout::CubeHorizontalCross`]
//!   (4:3): HDRShop's cube crosses (cube_cross.rs).
//!
//! The Debevec layouts are defined in his frame (+y up, forward −z) and rotated into P
//! so that their forward is P's +x (the lat-long image centre) and their up P's +z
//! (debevec_frame.rs).

use super::angular_map;
use super::convention::{direction_from_uv, uv_from_direction};
use super::cube_cross::Cross;
use super::error::{ProbeError, ProbeResult};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProbeLayout {
    /// Equirectangular in the convention of convention.rs; width = 2 × height.
    LatLong,
    /// Debevec's angular map: square, centre forward, rim straight back.
    Angular,
    /// Cube map as a vertical cross, faces F × F, image 3F × 4F; the back face below
    /// the down face, upside down.
    CubeVerticalCross,
    /// Cube map as a horizontal cross, faces F × F, image 4F × 3F; the back face right
    /// of the right face, upright.
    CubeHorizontalCross,
}

impl ProbeLayout {
    pub const ALL: [ProbeLayout; 4] = [
        ProbeLayout::LatLong,
        ProbeLayout::Angular,
        ProbeLayout::CubeVerticalCross,
        ProbeLayout::CubeHorizontalCross,
    ];

    /// The layout an image of this size must be in: 2:1 lat-long, 1:1 angular, 3:4
    /// vertical cross, 4:3 horizontal cross (exact ratios); `None` for any other shape.
    pub fn detect(width: usize, height: usize) -> Option<ProbeLayout> {
        ProbeLayout::ALL.into_iter().find(|l| l.check_shape(width, height).is_ok())
    }

    /// A short name for messages and documents.
    pub fn name(self) -> &'static str {
        match self {
            ProbeLayout::LatLong => "lat-long",
            ProbeLayout::Angular => "angular map",
            ProbeLayout::CubeVerticalCross => "cube vertical cross",
            ProbeLayout::CubeHorizontalCross => "cube horizontal cross",
        }
    }

    /// `Ok` if a `width × height` image can be in this layout.
    pub fn check_shape(self, width: usize, height: usize) -> ProbeResult<()> {
        let shape_err = |reason: String| Err(ProbeError::Shape { width, height, reason });
        if width == 0 || height == 0 {
            return shape_err("an image needs at least one pixel".into());
        }
        match self {
            ProbeLayout::LatLong if width != 2 * height => {
                shape_err("a lat-long probe is 2:1 (width = 2 x height)".into())
            }
            ProbeLayout::Angular if width != height => shape_err("an angular map is square".into()),
            ProbeLayout::CubeVerticalCross | ProbeLayout::CubeHorizontalCross => {
                let (cols, rows) = self.cross().map_or((1, 1), Cross::cells);
                if !width.is_multiple_of(cols) || !height.is_multiple_of(rows) || width / cols != height / rows {
                    shape_err(format!(
                        "a {} is {cols} x {rows} square faces (width = {cols}F, height = {rows}F)",
                        self.name()
                    ))
                } else {
                    Ok(())
                }
            }
            _ => Ok(()),
        }
    }

    pub(crate) fn cross(self) -> Option<Cross> {
        match self {
            ProbeLayout::CubeVerticalCross => Some(Cross::Vertical),
            ProbeLayout::CubeHorizontalCross => Some(Cross::Horizontal),
            _ => None,
        }
    }

    /// The probe-frame unit direction of image point (s, t); `None` where the picture
    /// holds no direction (outside an angular map's disc, the empty cells of a cross).
    pub fn direction_from_image(self, s: f64, t: f64) -> Option<[f64; 3]> {
        match self {
            ProbeLayout::LatLong => Some(direction_from_uv(s, t)),
            ProbeLayout::Angular => angular_map::direction(s, t),
            ProbeLayout::CubeVerticalCross => Cross::Vertical.direction(s, t),
            ProbeLayout::CubeHorizontalCross => Cross::Horizontal.direction(s, t),
        }
    }

    /// The image point (s, t) that shows probe-frame direction `d` (any length);
    /// `None` for a zero or non-finite direction.
    pub fn image_from_direction(self, d: [f64; 3]) -> Option<(f64, f64)> {
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        Some(match self {
            ProbeLayout::LatLong => uv_from_direction(d)?,
            ProbeLayout::Angular => angular_map::image_point(d),
            ProbeLayout::CubeVerticalCross => Cross::Vertical.image_point(d),
            ProbeLayout::CubeHorizontalCross => Cross::Horizontal.image_point(d),
        })
    }

    /// The lat-long width that keeps about the picture's resolution where it is finest
    /// along the forward direction: the image's own width for lat-long; N for an N × N
    /// angular map (π/(N/2) rad a pixel at the centre, as a N × N/2 lat-long has); 4F for
    /// a cross of F × F faces (90° over F pixels at a face centre).
    pub fn natural_latlong_width(self, width: usize, height: usize) -> usize {
        let width_px = match self {
            ProbeLayout::LatLong | ProbeLayout::Angular => width,
            ProbeLayout::CubeVerticalCross | ProbeLayout::CubeHorizontalCross => {
                4 * self.cross().map_or(height, |c| height / c.cells().1)
            }
        };
        // Even, so that the lat-long is 2:1 with whole rows.
        width_px.max(2) & !1
    }

    /// How far apart on the sphere (radians) neighbouring pixels of a `width × height`
    /// image are near unit direction `d`: (along θ, along φ). For the Debevec layouts,
    /// whose pixel grid is not aligned with θ and φ, both are √(pixel solid angle), so
    /// that K samples per axis put about K² samples in each pixel even where pixels are
    /// long and thin (an angular map's rim). resample.rs sizes its supersampling from it.
    pub(crate) fn local_pixel_extent_rad(self, d: [f64; 3], width: usize, height: usize) -> (f64, f64) {
        use std::f64::consts::PI;
        let extent = match self {
            ProbeLayout::LatLong => {
                let sin_theta = (d[0] * d[0] + d[1] * d[1]).sqrt();
                return (PI / height as f64, 2.0 * PI / width as f64 * sin_theta);
            }
            ProbeLayout::Angular => {
                // A pixel is 2/N in (a, b): π·2/N radially, and sin(πr)/r · 2/N
                // tangentially, which shrinks to 0 toward the rim (straight back).
                let pixel = 2.0 / width as f64;
                let (s, t) = angular_map::image_point(d);
                let r = ((2.0 * s - 1.0).powi(2) + (1.0 - 2.0 * t).powi(2)).sqrt();
                let tangential = if r > 0.0 { (PI * r).sin() / r } else { PI };
                pixel * (PI * tangential).sqrt()
            }
            ProbeLayout::CubeVerticalCross | ProbeLayout::CubeHorizontalCross => {
                // A face pixel is 2/F square in face coordinates; at (fa, fb) it subtends
                // (2/F)² / (1 + fa² + fb²)^(3/2) sr.
                let cross = self.cross().unwrap_or(Cross::Vertical);
                let face_px = height / cross.cells().1;
                let (fa, fb, _) = cross.face_coordinates(d);
                2.0 / face_px as f64 / (1.0 + fa * fa + fb * fb).powf(0.75)
            }
        };
        (extent, extent)
    }
}

impl std::fmt::Display for ProbeLayout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_follows_the_documented_ratios() {
        assert_eq!(ProbeLayout::detect(512, 256), Some(ProbeLayout::LatLong));
        assert_eq!(ProbeLayout::detect(300, 300), Some(ProbeLayout::Angular));
        assert_eq!(ProbeLayout::detect(96, 128), Some(ProbeLayout::CubeVerticalCross));
        assert_eq!(ProbeLayout::detect(128, 96), Some(ProbeLayout::CubeHorizontalCross));
        assert_eq!(ProbeLayout::detect(97, 128), None);
        assert_eq!(ProbeLayout::detect(640, 480 + 1), None);
        assert_eq!(ProbeLayout::detect(0, 0), None);
        let err = ProbeLayout::CubeVerticalCross.check_shape(100, 100).expect_err("square");
        assert!(err.to_string().contains("3 x 4"), "{err}");
    }

    #[test]
    fn every_layout_maps_forward_up_and_right_to_the_same_probe_directions() {
        // Forward is probe +x (lat-long centre); each layout's image point for a
        // direction must map back to that direction.
        let directions = [
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, -1.0, 0.0],
            [0.3, 0.4, -0.5],
            [-0.7, 0.2, 0.1],
        ];
        for layout in ProbeLayout::ALL {
            for d in directions {
                let (s, t) = layout.image_from_direction(d).expect("direction");
                let back = layout.direction_from_image(s, t).expect("mapped");
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                assert!((0..3).all(|i| (back[i] - d[i] / len).abs() < 1e-12), "{layout}: {d:?} -> {back:?}");
            }
            assert_eq!(layout.image_from_direction([0.0; 3]), None);
        }
    }

    #[test]
    fn natural_widths_are_even_and_follow_the_doc() {
        assert_eq!(ProbeLayout::LatLong.natural_latlong_width(512, 256), 512);
        assert_eq!(ProbeLayout::Angular.natural_latlong_width(301, 301), 300);
        assert_eq!(ProbeLayout::CubeVerticalCross.natural_latlong_width(96, 128), 128);
        assert_eq!(ProbeLayout::CubeHorizontalCross.natural_latlong_width(128, 96), 128);
    }
}
