//! The frame code: a few bits every pattern carries, so each grabbed frame can be
//! checked against the pattern it should show and a late frame (still the previous
//! pattern, or a mix of both) is caught instead of averaged in.
//!
//! Any lit screen pixel lights the object, so the code does not go on the screen: it
//! sits on projector cells the rig file names, whose light falls on a witness card
//! behind a baffle (hidden from the object, seen by the cameras). Each bit is a pair of
//! cells, one lit and one dark (Manchester): bit `i` is 1 when cell `2i` is the lit
//! one. So every coded frame lights the same number of cells whatever its code, and a
//! bit reads by comparing its two cells, with no threshold that would depend on the
//! exposure.
//!
//! How clearly a bit reads: `|A − B|` over the brighter cell's height above the card's
//! darkest cell. 1 for a clean frame, whatever the exposure, the projector's black
//! level, a lit cell clipped at full well or the lens's fall-off over the card; a mix
//! of the previous pattern lowers it on every bit that changed.
//!
//! The code shown is the low `bits` bits of the plan's frame code, which counts the
//! plan's shows one by one: consecutive patterns always differ in bit 0, so a frame
//! that still shows the previous pattern, or mixes it in, always has a bit that reads
//! wrong or weak.

use crate::frame::Frame;
use serde::{Deserialize, Serialize};

/// A rectangle of pixels: its top-left pixel and its size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PixelRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl PixelRect {
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x && y >= self.y && x - self.x < self.width && y - self.y < self.height
    }
    /// Whether it lies inside a `width × height` image.
    pub fn fits(&self, width: u32, height: u32) -> bool {
        self.width > 0
            && self.height > 0
            && self.x.checked_add(self.width).is_some_and(|r| r <= width)
            && self.y.checked_add(self.height).is_some_and(|b| b <= height)
    }
    pub fn overlaps(&self, other: &PixelRect) -> bool {
        let (ax1, ay1) = (self.x as u64 + self.width as u64, self.y as u64 + self.height as u64);
        let (bx1, by1) = (other.x as u64 + other.width as u64, other.y as u64 + other.height as u64);
        (self.x as u64) < bx1 && (other.x as u64) < ax1 && (self.y as u64) < by1 && (other.y as u64) < ay1
    }
    /// The middle of the rectangle, a quarter of each side trimmed (at least one pixel
    /// kept): what is read, away from the blurred edges of a cell's image.
    pub fn core(&self) -> PixelRect {
        let (mx, my) = (self.width / 4, self.height / 4);
        PixelRect { x: self.x + mx, y: self.y + my, width: (self.width - 2 * mx).max(1), height: (self.height - 2 * my).max(1) }
    }
    pub fn area_px(&self) -> u64 {
        self.width as u64 * self.height as u64
    }
    /// `count` rectangles of `size`, the first at `first`, each `step` from the last.
    pub fn row(count: usize, first: [u32; 2], size: [u32; 2], step: [u32; 2]) -> Vec<PixelRect> {
        (0..count as u32)
            .map(|i| PixelRect {
                x: first[0].saturating_add(i.saturating_mul(step[0])),
                y: first[1].saturating_add(i.saturating_mul(step[1])),
                width: size[0],
                height: size[1],
            })
            .collect()
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameCodeError {
    #[error("a frame code has 1 to 16 bits, not {0}")]
    Bits(u32),
    #[error("{bits} bits need {} cells, {cells} given", 2 * bits)]
    CellCount { bits: u32, cells: usize },
    #[error("cell {index} ({rect:?}) is empty or outside the {width} × {height} image")]
    Outside { index: usize, rect: PixelRect, width: u32, height: u32 },
    #[error("cells {a} and {b} overlap")]
    Overlap { a: usize, b: usize },
    #[error("the lit cells' drive value {0} is not in (0, 1]")]
    Drive(f32),
}

/// Where a projector shows the code, in projector pixels, and how bright.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameCodeLayout {
    pub bits: u32,
    /// `2 × bits` cells: bit `i` on cells `2i` (lit for a 1) and `2i + 1` (lit for a 0).
    pub cells: Vec<PixelRect>,
    /// Drive value of a lit cell, every primary; a dark cell shows 0.
    pub lit_drive: f32,
}

impl FrameCodeLayout {
    /// A checked layout for a `width × height` projector.
    pub fn new(bits: u32, cells: Vec<PixelRect>, lit_drive: f32, (width, height): (u32, u32)) -> Result<Self, FrameCodeError> {
        check_cells(bits, &cells, width, height)?;
        if !(lit_drive > 0.0 && lit_drive <= 1.0) {
            return Err(FrameCodeError::Drive(lit_drive));
        }
        Ok(FrameCodeLayout { bits, cells, lit_drive })
    }
    fn mask(&self) -> u64 {
        (1u64 << self.bits) - 1
    }
    /// The code a frame shows for the plan's frame code.
    pub fn shown_value(&self, frame_code: u64) -> u32 {
        (frame_code & self.mask()) as u32
    }
    /// Drive value per cell for a frame code (in cell order).
    pub fn cell_drives(&self, frame_code: u64) -> Vec<f32> {
        let value = self.shown_value(frame_code);
        (0..2 * self.bits)
            .map(|cell| {
                let bit = (value >> (cell / 2)) & 1 == 1;
                let lit = if cell % 2 == 0 { bit } else { !bit };
                if lit {
                    self.lit_drive
                } else {
                    0.0
                }
            })
            .collect()
    }
    /// The cell a projector pixel belongs to, if any.
    pub fn cell_at(&self, x: u32, y: u32) -> Option<usize> {
        self.cells.iter().position(|c| c.contains(x, y))
    }
    /// Projector pixels a coded frame lights (the same for every code).
    pub fn lit_area_px(&self) -> u64 {
        self.cells.iter().step_by(2).map(PixelRect::area_px).sum()
    }
}

/// Where one camera sees the witness card's cells, in sensor pixels, in the layout's
/// cell order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CodeView {
    pub cells: Vec<PixelRect>,
}

impl CodeView {
    pub fn new(bits: u32, cells: Vec<PixelRect>, (width, height): (u32, u32)) -> Result<Self, FrameCodeError> {
        check_cells(bits, &cells, width, height)?;
        Ok(CodeView { cells })
    }
}

fn check_cells(bits: u32, cells: &[PixelRect], width: u32, height: u32) -> Result<(), FrameCodeError> {
    if !(1..=16).contains(&bits) {
        return Err(FrameCodeError::Bits(bits));
    }
    if cells.len() != 2 * bits as usize {
        return Err(FrameCodeError::CellCount { bits, cells: cells.len() });
    }
    for (index, rect) in cells.iter().enumerate() {
        if !rect.fits(width, height) {
            return Err(FrameCodeError::Outside { index, rect: *rect, width, height });
        }
        if let Some(b) = cells[..index].iter().position(|o| o.overlaps(rect)) {
            return Err(FrameCodeError::Overlap { a: b, b: index });
        }
    }
    Ok(())
}

/// The code as one frame shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct CodeReading {
    pub value: u32,
    /// Per bit `|A − B|` of its two cells' mean signals over the brighter one's height
    /// above the card's darkest cell (1: a clean frame; 0: equal, or no card light).
    pub contrast: Vec<f64>,
    /// Mean counts above the pedestal per cell.
    pub cell_means_counts: Vec<f64>,
}

impl CodeReading {
    pub fn min_contrast(&self) -> f64 {
        self.contrast.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// How a grabbed frame's code compares with the one it should show.
#[derive(Debug, Clone, PartialEq)]
pub enum CodeCheck {
    /// The expected code, every bit clear.
    Shown,
    /// The previous pattern's code: the frame is late.
    Previous,
    /// Some other code (late by more than one pattern, or a wrong frame).
    Other { seen: u32 },
    /// A bit too weak to trust: the exposure saw two patterns, or the card is not
    /// where the view says.
    Unclear { min_contrast: f64 },
}

impl CodeReading {
    /// Compare with the code `expected` (a plan frame code) under `layout`; bits whose
    /// contrast is below `min_contrast` make the frame unclear (a mix of two patterns
    /// with more than about `1 − min_contrast` of the previous one shows as one).
    pub fn check(&self, layout: &FrameCodeLayout, expected_frame_code: u64, min_contrast: f64) -> CodeCheck {
        let weakest = self.min_contrast();
        if !(weakest >= min_contrast) {
            return CodeCheck::Unclear { min_contrast: weakest };
        }
        let expected = layout.shown_value(expected_frame_code);
        if self.value == expected {
            CodeCheck::Shown
        } else if Some(self.value) == expected_frame_code.checked_sub(1).map(|c| layout.shown_value(c)) {
            CodeCheck::Previous
        } else {
            CodeCheck::Other { seen: self.value }
        }
    }
}

/// The samples of a card cell's core (`PixelRect::core`) in a frame: their mean,
/// variance, largest value and count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreSamples {
    pub mean: f64,
    pub variance: f64,
    pub max: u16,
    pub count: u64,
}

/// A cell's core in `frame`, whose first pixel sits at `roi_origin` on the sensor (the
/// cell is in sensor pixels); every channel of a pixel counts.
pub fn cell_core_samples(frame: &Frame, cell: &PixelRect, roi_origin: (u32, u32)) -> Result<CoreSamples, String> {
    let (w, h) = (frame.meta.width, frame.meta.height);
    let channels = frame.meta.pixel_format.channels();
    let core = cell.core();
    let (Some(x0), Some(y0)) = (core.x.checked_sub(roi_origin.0), core.y.checked_sub(roi_origin.1)) else {
        return Err(format!("{cell:?} is outside the frame's region of interest"));
    };
    let local = PixelRect { x: x0, y: y0, ..core };
    if !local.fits(w, h) {
        return Err(format!("{cell:?} is outside the {w} × {h} frame"));
    }
    let (mut sum, mut sum_sq, mut max) = (0f64, 0f64, 0u16);
    for y in local.y..local.y + local.height {
        let row = (y as usize * w as usize + local.x as usize) * channels;
        for z in &frame.samples[row..row + local.width as usize * channels] {
            let v = *z as f64;
            sum += v;
            sum_sq += v * v;
            max = max.max(*z);
        }
    }
    let count = local.area_px() * channels as u64;
    let mean = sum / count as f64;
    Ok(CoreSamples { mean, variance: (sum_sq / count as f64 - mean * mean).max(0.0), max, count })
}

/// The span from the darkest to the brightest cell must exceed the worst cell mean's
/// standard error this many times (and half a count, for noise-free frames) to read.
const MIN_SPAN_STANDARD_ERRORS: f64 = 20.0;

/// Read the code off a frame. `roi_origin` is where the frame's first pixel sits on the
/// sensor (the view is in sensor pixels). Every channel of a pixel counts (a Bayer
/// mosaic's photosites alike: the card is grey).
pub fn read_code(frame: &Frame, view: &CodeView, roi_origin: (u32, u32)) -> Result<CodeReading, String> {
    let (w, h) = (frame.meta.width, frame.meta.height);
    let channels = frame.meta.pixel_format.channels();
    if frame.samples.len() != (w as usize) * (h as usize) * channels {
        return Err(format!("frame of {w} × {h} has {} samples", frame.samples.len()));
    }
    let pedestal = frame.meta.pedestal_counts;
    let mut means = Vec::with_capacity(view.cells.len());
    let mut worst_standard_error = 0.0f64;
    for (i, cell) in view.cells.iter().enumerate() {
        let core = cell_core_samples(frame, cell, roi_origin).map_err(|e| format!("code cell {i}: {e}"))?;
        worst_standard_error = worst_standard_error.max((core.variance / core.count as f64).sqrt());
        means.push((core.mean - pedestal).max(0.0));
    }
    // Each bit as its brighter cell's height above the card's darkest cell, and how
    // much of that its darker cell reaches: neither the projector's black level nor a
    // lit cell clipped at full well nor the lens's fall-off across the card moves the
    // figure. A clean frame reads 1 on every bit; one that mixes a fraction f of the
    // previous pattern reads (1 − 2f)/(1 − f) on the bits that changed. A card whose
    // cells all lie within the noise of each other (no code light at all) reads 0.
    let brightest = means.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let darkest = means.iter().copied().fold(f64::INFINITY, f64::min);
    let readable = brightest - darkest > MIN_SPAN_STANDARD_ERRORS * worst_standard_error.max(0.5);
    let mut value = 0u32;
    let mut contrast = Vec::with_capacity(means.len() / 2);
    for (bit, pair) in means.chunks_exact(2).enumerate() {
        let (a, b) = (pair[0], pair[1]);
        let height = a.max(b) - darkest;
        contrast.push(if readable && height > 0.0 { (a - b).abs() / height } else { 0.0 });
        if a > b {
            value |= 1 << bit;
        }
    }
    Ok(CodeReading { value, contrast, cell_means_counts: means })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::ClockTime;
    use crate::frame::{FrameMeta, PixelFormat};

    fn layout() -> FrameCodeLayout {
        FrameCodeLayout::new(4, PixelRect::row(8, [0, 0], [8, 8], [10, 0]), 1.0, (100, 20)).unwrap()
    }

    fn view() -> CodeView {
        CodeView::new(4, PixelRect::row(8, [2, 3], [6, 6], [7, 0]), (64, 16)).unwrap()
    }

    /// A mono frame with each cell at `lit_counts × drive` over a pedestal of 64.
    fn frame_showing(drives: &[f32], lit_counts: f64) -> Frame {
        let (w, h) = (64u32, 16u32);
        let mut samples = vec![64u16; (w * h) as usize];
        for (cell, d) in view().cells.iter().zip(drives) {
            for y in cell.y..cell.y + cell.height {
                for x in cell.x..cell.x + cell.width {
                    samples[(y * w + x) as usize] = (64.0 + lit_counts * *d as f64 + 2.0).round() as u16;
                }
            }
        }
        let meta = FrameMeta {
            camera: "c".into(),
            sequence_number: 1,
            exposure_secs: 0.01,
            gain_db: 0.0,
            pixel_format: PixelFormat::Mono16,
            bit_depth: 12,
            pedestal_counts: 64.0,
            exposure_start: ClockTime::ZERO,
            device_timestamp_secs: None,
            received: ClockTime::ZERO,
            width: w,
            height: h,
        };
        Frame { meta, samples }
    }

    #[test]
    fn every_code_lights_as_many_cells_and_reads_back() {
        let l = layout();
        for code in 0..40u64 {
            let drives = l.cell_drives(code);
            assert_eq!(drives.iter().filter(|d| **d > 0.0).count(), 4);
            let reading = read_code(&frame_showing(&drives, 1000.0), &view(), (0, 0)).unwrap();
            assert_eq!(reading.value, l.shown_value(code));
            assert_eq!(reading.check(&l, code, 0.9), CodeCheck::Shown);
        }
    }

    #[test]
    fn a_frame_still_showing_the_previous_pattern_is_late() {
        let l = layout();
        let reading = read_code(&frame_showing(&l.cell_drives(16), 1000.0), &view(), (0, 0)).unwrap();
        assert_eq!(reading.check(&l, 17, 0.9), CodeCheck::Previous);
        assert_eq!(reading.check(&l, 19, 0.9), CodeCheck::Other { seen: 0 });
    }

    #[test]
    fn an_exposure_over_two_patterns_is_unclear() {
        let l = layout();
        let (old, new) = (l.cell_drives(6), l.cell_drives(7));
        // 10 % of the exposure still saw the previous pattern.
        let mixed: Vec<f32> = old.iter().zip(&new).map(|(o, n)| 0.1 * o + 0.9 * n).collect();
        let reading = read_code(&frame_showing(&mixed, 1000.0), &view(), (0, 0)).unwrap();
        // (1 − 2f) / (1 − f) on the bit that changed.
        assert!(matches!(reading.check(&l, 7, 0.9), CodeCheck::Unclear { min_contrast } if (min_contrast - 0.8 / 0.9).abs() < 0.01), "{reading:?}");
        // A dark card (no light at all) is unclear too, not code 0.
        let dark = read_code(&frame_showing(&[0.0; 8], 1000.0), &view(), (0, 0)).unwrap();
        assert!(matches!(dark.check(&l, 0, 0.9), CodeCheck::Unclear { .. }));
    }

    #[test]
    fn a_clipped_lit_cell_over_a_bright_black_level_still_reads_clean() {
        let l = layout();
        // Lit cells 30 000 counts (clipped at 4095), dark ones 600 (black light).
        let drives: Vec<f32> = l.cell_drives(9).iter().map(|d| if *d > 0.0 { 1.0 } else { 0.02 }).collect();
        let mut f = frame_showing(&drives, 30000.0);
        for z in &mut f.samples {
            *z = (*z).min(4095);
        }
        let reading = read_code(&f, &view(), (0, 0)).unwrap();
        assert_eq!(reading.check(&l, 9, 0.9), CodeCheck::Shown, "{reading:?}");
        // 5 % of the previous pattern in the exposure lights the dark cells that
        // changed past the clip: caught.
        let (old, new) = (l.cell_drives(8), l.cell_drives(9));
        let mixed: Vec<f32> = old.iter().zip(&new).map(|(o, n)| (0.05 * o + 0.95 * n).max(0.02)).collect();
        let mut f = frame_showing(&mixed, 30000.0);
        for z in &mut f.samples {
            *z = (*z).min(4095);
        }
        assert!(matches!(read_code(&f, &view(), (0, 0)).unwrap().check(&l, 9, 0.9), CodeCheck::Unclear { .. }));
    }

    #[test]
    fn a_card_darker_at_one_end_still_reads_clean() {
        let l = layout();
        // The lens's fall-off: the far cells get 25 % less light than the near ones.
        let drives: Vec<f32> = l.cell_drives(11).iter().enumerate().map(|(i, d)| d * (1.0 - 0.25 * i as f32 / 7.0)).collect();
        let reading = read_code(&frame_showing(&drives, 1000.0), &view(), (0, 0)).unwrap();
        assert_eq!(reading.check(&l, 11, 0.95), CodeCheck::Shown, "{reading:?}");
    }

    #[test]
    fn cells_outside_the_image_or_overlapping_are_refused() {
        assert!(matches!(FrameCodeLayout::new(4, PixelRect::row(8, [0, 0], [8, 8], [10, 0]), 1.0, (60, 20)), Err(FrameCodeError::Outside { index: 6, .. })));
        assert!(matches!(FrameCodeLayout::new(4, PixelRect::row(8, [0, 0], [8, 8], [4, 0]), 1.0, (100, 20)), Err(FrameCodeError::Overlap { a: 0, b: 1 })));
        assert!(matches!(FrameCodeLayout::new(4, PixelRect::row(6, [0, 0], [8, 8], [10, 0]), 1.0, (100, 20)), Err(FrameCodeError::CellCount { .. })));
        assert!(matches!(FrameCodeLayout::new(0, vec![], 1.0, (100, 20)), Err(FrameCodeError::Bits(0))));
        assert!(matches!(FrameCodeLayout::new(4, PixelRect::row(8, [0, 0], [8, 8], [10, 0]), 0.0, (100, 20)), Err(FrameCodeError::Drive(_))));
    }

    #[test]
    fn a_view_outside_the_region_of_interest_is_an_error() {
        let f = frame_showing(&layout().cell_drives(1), 1000.0);
        assert!(read_code(&f, &view(), (10, 0)).unwrap_err().contains("region of interest"));
    }
}
