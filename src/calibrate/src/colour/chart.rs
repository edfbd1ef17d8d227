//! The camera-from-probe transform `C` from a colour chart: 24 patches (4 rows × 6,
//! the ColorChecker Classic's colours and order) of known linear probe RGB, mounted in
//! the band between the two rows of a 2 × 2 tag36h11 board, so the chart's pose comes
//! from its tags and every patch is found through the calibrated camera model.
//!
//! Probe RGB is linear with sRGB (Rec. 709) primaries and D65 white, as published light
//! probes are; a patch's reference value is its colour under the reference lamp (the
//! chart maker's sRGB values, decoded by the sRGB transfer function). What the camera
//! measures of a patch is `E · C v` (the lamp's strength `E` unknown and common), so `C`
//! comes out at the measurement's scale; it is normalised so that `C · 1` has unit
//! green (the region scales absorb the scale either way).
//!
//! Layout, in the chart board's frame (apriltag's `Board`: origin at tag 0's outer
//! top-left corner, x right, y down, metres): tags of 32 mm, 176 mm apart, so the chart
//! is 240 mm square; the patches are 32 mm squares at a 40 mm pitch starting at
//! (4, 40) mm, on black. A patch is read over its central `inset` share
//! (`PATCH_READ_FRACTION`), so a pose error of a few millimetres (or the print's edge
//! blur) never mixes in the black between patches.

use crate::colour::mixing::{fit_camera_from_probe, ProbeTransformFit};
use crate::error::CalibrateError;
use nalgebra::{Isometry3, Point3};
use vilcap_apriltag::{Board, PoseConfig, PoseSolver, TagObservation};
use vilcap_scene::calibration::CameraIntrinsics;

/// The ColorChecker Classic's patches as 8-bit sRGB (BabelColor's average of measured
/// charts, D65), row by row from dark skin to black.
pub const CLASSIC_SRGB8: [[u8; 3]; 24] = [
    [115, 82, 68],
    [194, 150, 130],
    [98, 122, 157],
    [87, 108, 67],
    [133, 128, 177],
    [103, 189, 170],
    [214, 126, 44],
    [80, 91, 166],
    [193, 90, 99],
    [94, 60, 108],
    [157, 188, 64],
    [224, 163, 46],
    [56, 61, 150],
    [70, 148, 73],
    [175, 54, 60],
    [231, 199, 31],
    [187, 86, 149],
    [8, 133, 161],
    [243, 243, 242],
    [200, 200, 200],
    [160, 160, 160],
    [122, 122, 121],
    [85, 85, 85],
    [52, 52, 52],
];

/// The central share of each patch's side that is read.
pub const PATCH_READ_FRACTION: f64 = 0.5;
/// Fewest camera pixels a patch's read area must cover.
pub const MIN_PIXELS_PER_PATCH: usize = 64;

/// The sRGB transfer function's inverse (IEC 61966-2-1): an 8-bit code to linear.
pub fn srgb8_to_linear(code: u8) -> f64 {
    let v = f64::from(code) / 255.0;
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// A chart: its tag board, patch grid and reference colours.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourChart {
    pub board: Board,
    pub rows: u32,
    pub cols: u32,
    pub patch_size_m: f64,
    pub patch_pitch_m: f64,
    /// The board-frame (x, y) of patch 0's top-left corner.
    pub first_patch_m: [f64; 2],
    /// Linear probe RGB per patch, row-major.
    pub reference_probe_rgb: Vec<[f64; 3]>,
}

impl ColourChart {
    /// The ColorChecker Classic on its 2 × 2 tag mount (tags 200–203).
    pub fn classic() -> ColourChart {
        ColourChart {
            board: Board { rows: 2, cols: 2, tag_size_m: 0.032, tag_spacing_m: 0.176, first_id: 200 },
            rows: 4,
            cols: 6,
            patch_size_m: 0.032,
            patch_pitch_m: 0.04,
            first_patch_m: [0.004, 0.04],
            reference_probe_rgb: CLASSIC_SRGB8.iter().map(|c| c.map(srgb8_to_linear)).collect(),
        }
    }

    pub fn patch_count(&self) -> usize {
        (self.rows * self.cols) as usize
    }

    /// Patch `i`'s square shrunk about its centre to `fraction` of its side, as the
    /// board-frame corners (clockwise as seen on the print).
    pub fn patch_corners_m(&self, i: usize, fraction: f64) -> [Point3<f64>; 4] {
        let (r, c) = ((i / self.cols as usize) as f64, (i % self.cols as usize) as f64);
        let half = 0.5 * self.patch_size_m * fraction;
        let cx = self.first_patch_m[0] + c * self.patch_pitch_m + 0.5 * self.patch_size_m;
        let cy = self.first_patch_m[1] + r * self.patch_pitch_m + 0.5 * self.patch_size_m;
        [[-half, -half], [half, -half], [half, half], [-half, half]].map(|[dx, dy]| Point3::new(cx + dx, cy + dy, 0.0))
    }

    /// Whether board-frame (x, y) is on the chart's black body (the band between the
    /// tag rows, clear of the tags' white rings by one cell).
    pub fn on_body_m(&self, x: f64, y: f64) -> bool {
        let cell = self.board.tag_size_m / 8.0;
        let [w, _] = self.board.extent_m();
        let (top, bottom) = (self.board.tag_size_m + cell, self.board.tag_size_m + self.board.tag_spacing_m - cell);
        (-2.0 * cell..w + 2.0 * cell).contains(&x) && (top..bottom).contains(&y)
    }

    /// The patch (row-major index) whose whole square holds (x, y), if any.
    pub fn patch_at_m(&self, x: f64, y: f64) -> Option<usize> {
        let (u, v) = ((x - self.first_patch_m[0]) / self.patch_pitch_m, (y - self.first_patch_m[1]) / self.patch_pitch_m);
        let (c, r) = (u.floor(), v.floor());
        let inside = u - c <= self.patch_size_m / self.patch_pitch_m && v - r <= self.patch_size_m / self.patch_pitch_m;
        (inside && (0.0..f64::from(self.cols)).contains(&c) && (0.0..f64::from(self.rows)).contains(&r)).then(|| (r as u32 * self.cols + c as u32) as usize)
    }
}

/// Linear camera signal per pixel and channel (dark removed, flat field divided out),
/// row-major, one image per colour filter (R, G, B), all `width × height`.
#[derive(Debug, Clone, Copy)]
pub struct ChartImages<'a> {
    pub width_px: u32,
    pub height_px: u32,
    pub rgb: [&'a [f64]; 3],
}

/// What was read of one patch.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchReading {
    pub camera_rgb: [f64; 3],
    pub pixels: usize,
    /// Per channel, the pixels' standard deviation over their mean.
    pub spread_rel: [f64; 3],
}

/// The chart as measured: its pose and every patch.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartMeasurement {
    pub camera_from_chart: Isometry3<f64>,
    pub tags_used: usize,
    pub pose_rms_px: f64,
    pub patches: Vec<PatchReading>,
}

/// `C` from the chart, normalised to `(C · 1)_green = 1`, and how well it explains the
/// patches.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartFit {
    pub fit: ProbeTransformFit,
    pub measurement: ChartMeasurement,
}

/// Finds the chart from its tags (`observations` in OpenCV's pixel convention, with the
/// camera's calibrated `intrinsics`) and reads every patch's mean over its central
/// share. A patch whose read area leaves the image, or covers too few pixels, is an
/// error naming it: every reference colour is needed.
pub fn measure_chart(chart: &ColourChart, intrinsics: &CameraIntrinsics, observations: &[TagObservation], images: &ChartImages) -> Result<ChartMeasurement, CalibrateError> {
    let n = images.width_px as usize * images.height_px as usize;
    if let Some(c) = (0..3).find(|c| images.rgb[*c].len() != n) {
        return Err(CalibrateError::invalid(format!("images.rgb[{c}]"), format!("{} values for a {} x {} image", images.rgb[c].len(), images.width_px, images.height_px)));
    }
    if chart.reference_probe_rgb.len() != chart.patch_count() {
        return Err(CalibrateError::invalid("chart.reference_probe_rgb", format!("{} colours for {} patches", chart.reference_probe_rgb.len(), chart.patch_count())));
    }
    let solver = PoseSolver::new(&chart.board, intrinsics, &PoseConfig::default()).map_err(|e| CalibrateError::invalid("chart.board", e.to_string()))?;
    let ours: Vec<TagObservation> = observations.iter().filter(|o| chart.board.tag_ids().contains(&o.id)).cloned().collect();
    let pose = solver
        .solve(&ours)
        .map_err(|e| CalibrateError::invalid("chart tags", e.to_string()))?
        .ok_or_else(|| CalibrateError::TooFewSamples { input: "the chart's tags seen".into(), found: ours.len(), need: PoseConfig::default().min_tags })?;
    let camera_from_chart = pose.camera_from_board;
    let patches = (0..chart.patch_count())
        .map(|i| {
            let quad = chart
                .patch_corners_m(i, PATCH_READ_FRACTION)
                .map(|p| intrinsics.project(&(camera_from_chart * p)).map(|q| [q.x, q.y]))
                .into_iter()
                .collect::<Option<Vec<[f64; 2]>>>()
                .ok_or_else(|| CalibrateError::invalid(format!("patch {i}"), "behind the camera"))?;
            read_patch(i, &quad, images)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ChartMeasurement { camera_from_chart, tags_used: pose.tags_used(), pose_rms_px: pose.residual_rms_px, patches })
}

/// The mean of the pixels whose centres lie inside the convex quadrilateral `quad`.
fn read_patch(i: usize, quad: &[[f64; 2]], images: &ChartImages) -> Result<PatchReading, CalibrateError> {
    let (w, h) = (f64::from(images.width_px), f64::from(images.height_px));
    let (lo, hi) = quad.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])]));
    if lo[0] < 0.0 || lo[1] < 0.0 || hi[0] > w - 1.0 || hi[1] > h - 1.0 {
        return Err(CalibrateError::invalid(format!("patch {i}"), "not wholly in the image: move the chart to the image's centre"));
    }
    // The same sign of the cross product against every edge: inside a convex polygon.
    let inside = |x: f64, y: f64| {
        let sides = (0..quad.len()).map(|k| {
            let (a, b) = (quad[k], quad[(k + 1) % quad.len()]);
            (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        });
        let (mut pos, mut neg) = (false, false);
        for s in sides {
            pos |= s > 0.0;
            neg |= s < 0.0;
        }
        !(pos && neg)
    };
    let (mut sum, mut sum2, mut count) = ([0.0f64; 3], [0.0f64; 3], 0usize);
    for y in lo[1].ceil() as u32..=hi[1].floor() as u32 {
        for x in lo[0].ceil() as u32..=hi[0].floor() as u32 {
            if inside(f64::from(x), f64::from(y)) {
                let k = y as usize * images.width_px as usize + x as usize;
                for c in 0..3 {
                    let v = images.rgb[c][k];
                    sum[c] += v;
                    sum2[c] += v * v;
                }
                count += 1;
            }
        }
    }
    if count < MIN_PIXELS_PER_PATCH {
        return Err(CalibrateError::TooFewSamples { input: format!("patch {i}'s pixels"), found: count, need: MIN_PIXELS_PER_PATCH });
    }
    let nf = count as f64;
    let mean = sum.map(|s| s / nf);
    let spread_rel = [0, 1, 2].map(|c| ((sum2[c] / nf - mean[c] * mean[c]).max(0.0)).sqrt() / mean[c].abs().max(f64::MIN_POSITIVE));
    Ok(PatchReading { camera_rgb: mean, pixels: count, spread_rel })
}

/// `C` by least squares over the patches, normalised to `(C · 1)_green = 1`.
pub fn fit_chart(chart: &ColourChart, measurement: ChartMeasurement) -> Result<ChartFit, CalibrateError> {
    let camera: Vec<[f64; 3]> = measurement.patches.iter().map(|p| p.camera_rgb).collect();
    let mut fit = fit_camera_from_probe(&chart.reference_probe_rgb, &camera)?;
    let green: f64 = fit.transform.camera_from_probe[1].iter().sum();
    if !(green.is_finite() && green > 0.0) {
        return Err(CalibrateError::Unphysical { quantity: "camera_from_probe", reason: format!("white looks {green} in green; the chart's light is off or its patches misread") });
    }
    fit.transform.camera_from_probe = fit.transform.camera_from_probe.map(|row| row.map(|v| v / green));
    Ok(ChartFit { fit, measurement })
}

/// The largest entry difference of two colour matrices (`C`, or the mixing `M`) after
/// normalising both so that `X · 1` has unit green.
pub fn unit_green_matrix_error(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let (ga, gb): (f64, f64) = (a[1].iter().sum(), b[1].iter().sum());
    (0..9).map(|i| (a[i / 3][i % 3] / ga - b[i / 3][i % 3] / gb).abs()).fold(0.0, f64::max)
}
