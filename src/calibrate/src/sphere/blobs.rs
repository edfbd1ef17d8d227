//! Lit blocks seen in the sphere: blobs, their sub-pixel centroids (an adaptive
//! threshold per blob), and which projector block each blob is (a binary code over
//! frames).
//!
//! **Why a threshold per blob.** The reflections of equal blocks differ in brightness
//! by the sphere's Fresnel factor, the screen's fall-off and the reflection's local
//! magnification, and they sit on a background (the black projector's light, flare)
//! that varies over the disc; one global threshold would clip a faint blob's skirt on
//! one side and let a bright one's neighbour in. Each blob therefore gets its own
//! background (the median of its window's border) and its own threshold (a fraction of
//! its own peak above that background), and its centroid weights each pixel by how far
//! it is above that threshold — a weight that is continuous in the value, so a noisy
//! pixel crossing the threshold moves the centroid by little.

use crate::error::CalibrateError;

/// A linear, dark-subtracted mono image (or a region of one). `origin_px` is where its
/// pixel (0, 0) lies in the full camera image, so every position reported is in the
/// camera's own pixel coordinates (pixel centres at integers, OpenCV's convention).
#[derive(Debug, Clone, PartialEq)]
pub struct MonoImage {
    pub width_px: u32,
    pub height_px: u32,
    pub origin_px: [f64; 2],
    /// Row-major, `width_px × height_px`.
    pub pixels: Vec<f32>,
}

impl MonoImage {
    pub fn new(width_px: u32, height_px: u32, origin_px: [f64; 2], pixels: Vec<f32>) -> Result<MonoImage, CalibrateError> {
        let image = MonoImage { width_px, height_px, origin_px, pixels };
        image.check()?;
        Ok(image)
    }

    /// The checks of `new`, for an image built field by field.
    pub(crate) fn check(&self) -> Result<(), CalibrateError> {
        let MonoImage { width_px, height_px, origin_px, pixels } = self;
        let (width_px, height_px) = (*width_px, *height_px);
        if width_px == 0 || height_px == 0 {
            return Err(CalibrateError::invalid("image", "it is empty"));
        }
        if pixels.len() != width_px as usize * height_px as usize {
            return Err(CalibrateError::invalid("image", format!("{} pixels for {width_px} × {height_px}", pixels.len())));
        }
        if let Some(i) = pixels.iter().position(|v| !v.is_finite()) {
            return Err(CalibrateError::invalid("image", format!("pixel {i} is not finite")));
        }
        if !(origin_px[0].is_finite() && origin_px[1].is_finite()) {
            return Err(CalibrateError::invalid("image.origin_px", "must be finite"));
        }
        Ok(())
    }

    pub(crate) fn at(&self, x: usize, y: usize) -> f32 {
        self.pixels[y * self.width_px as usize + x]
    }

    /// Bilinear sample at local coordinates (`None` outside).
    pub(crate) fn bilinear(&self, x: f64, y: f64) -> Option<f64> {
        let (w, h) = (self.width_px as usize, self.height_px as usize);
        if !(x >= 0.0 && y >= 0.0 && x <= (w - 1) as f64 && y <= (h - 1) as f64) {
            return None;
        }
        let (x0, y0) = ((x.floor() as usize).min(w.saturating_sub(2)), (y.floor() as usize).min(h.saturating_sub(2)));
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (tx, ty) = (x - x0 as f64, y - y0 as f64);
        let v = |a: usize, b: usize| f64::from(self.at(a, b));
        Some(v(x0, y0) * (1.0 - tx) * (1.0 - ty) + v(x1, y0) * tx * (1.0 - ty) + v(x0, y1) * (1.0 - tx) * ty + v(x1, y1) * tx * ty)
    }
}

/// How blobs are found and measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlobConfig {
    /// Half-size of the square window a blob is measured in (px): it must hold the
    /// blob's skirt and be smaller than half the spacing of blobs shown together.
    pub window_radius_px: u32,
    /// A peak must stand this many noise σ (robust, from the whole image) above the
    /// image's median to be a blob.
    pub detection_sigma: f64,
    /// The per-blob threshold, as a fraction of the blob's peak above its background.
    pub threshold_fraction: f64,
}

impl Default for BlobConfig {
    fn default() -> Self {
        BlobConfig { window_radius_px: 6, detection_sigma: 10.0, threshold_fraction: 0.2 }
    }
}

/// One blob: its centroid in camera pixels and what it was measured against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    pub centroid_px: [f64; 2],
    pub peak: f64,
    pub background: f64,
    pub threshold: f64,
    /// Sum of the weights (value − threshold) over the pixels above it.
    pub flux: f64,
    pub pixels_used: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, f64::total_cmp);
    v[mid]
}

/// Every blob of `image`: local maxima above the detection level, strongest first, a
/// weaker peak within another's window dropped (it is that blob's noise or skirt), and
/// blobs whose window leaves the image dropped (their centroid would be cut).
pub fn find_blobs(image: &MonoImage, config: &BlobConfig) -> Result<Vec<Blob>, CalibrateError> {
    image.check()?;
    if !(config.threshold_fraction > 0.0 && config.threshold_fraction < 1.0) {
        return Err(CalibrateError::invalid("threshold_fraction", format!("{} is not in (0, 1)", config.threshold_fraction)));
    }
    if !(config.detection_sigma > 0.0) || config.window_radius_px == 0 {
        return Err(CalibrateError::invalid("blob config", "detection_sigma and window_radius_px must be positive"));
    }
    let (w, h) = (image.width_px as usize, image.height_px as usize);
    let r = config.window_radius_px as usize;
    if w < 2 * r + 3 || h < 2 * r + 3 {
        return Err(CalibrateError::invalid("image", format!("{w} × {h} px is smaller than one blob window ({} px)", 2 * r + 1)));
    }
    // Robust level and noise of the whole image (blobs are a small share of it).
    let stride = (w * h / 200_000).max(1);
    let sample: Vec<f64> = image.pixels.iter().step_by(stride).map(|v| f64::from(*v)).collect();
    let level = median(sample.clone());
    let mad = median(sample.iter().map(|v| (v - level).abs()).collect());
    let sigma = (1.4826 * mad).max(f64::from(f32::EPSILON) * level.abs().max(1.0));
    let detect = level + config.detection_sigma * sigma;
    let mut seeds = Vec::new();
    for y in r..h - r {
        for x in r..w - r {
            let v = image.at(x, y);
            if f64::from(v) <= detect {
                continue;
            }
            let is_max = (y - 1..=y + 1).all(|yy| (x - 1..=x + 1).all(|xx| (xx, yy) == (x, y) || image.at(xx, yy) < v || (image.at(xx, yy) == v && (yy, xx) > (y, x))));
            if is_max {
                seeds.push((v, x, y));
            }
        }
    }
    seeds.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut taken: Vec<(usize, usize)> = Vec::new();
    let mut blobs = Vec::new();
    for (peak, x, y) in seeds {
        if taken.iter().any(|(tx, ty)| tx.abs_diff(x) <= r && ty.abs_diff(y) <= r) {
            continue;
        }
        taken.push((x, y));
        let mut ring = Vec::with_capacity(8 * r);
        for yy in y - r..=y + r {
            for xx in x - r..=x + r {
                if yy == y - r || yy == y + r || xx == x - r || xx == x + r {
                    ring.push(f64::from(image.at(xx, yy)));
                }
            }
        }
        let background = median(ring);
        let peak = f64::from(peak);
        let threshold = background + config.threshold_fraction * (peak - background);
        let (mut sw, mut sx, mut sy, mut n) = (0.0, 0.0, 0.0, 0usize);
        for yy in y - r..=y + r {
            for xx in x - r..=x + r {
                let wgt = f64::from(image.at(xx, yy)) - threshold;
                if wgt > 0.0 {
                    (sw, sx, sy, n) = (sw + wgt, sx + wgt * xx as f64, sy + wgt * yy as f64, n + 1);
                }
            }
        }
        if !(sw > 0.0) {
            continue;
        }
        blobs.push(Blob { centroid_px: [image.origin_px[0] + sx / sw, image.origin_px[1] + sy / sw], peak, background, threshold, flux: sw, pixels_used: n });
    }
    Ok(blobs)
}

/// A block identified: its index in the grid and its centroid (the mean of its
/// centroids over every frame that lit it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodedBlock {
    pub block: usize,
    pub centroid_px: [f64; 2],
    /// Frames whose centroid went into the mean.
    pub frames: usize,
}

/// Which block each blob is. `all_lit` holds the blobs of the frame that lit every block;
/// `bit_frames[b]` those of the frame that lit the blocks whose index has bit `b` set
/// (`block_frame_bits` says which). A blob's code is read from the bit frames (a blob of
/// that frame within `match_radius_px`), so no assumption is made about how the sphere
/// orders or mirrors the grid. Codes that are not a block, or that two blobs share, are
/// dropped (a merged or missed blob), as are bit-frame blobs that match no lit blob.
pub fn decode_blocks(all_lit: &[Blob], bit_frames: &[Vec<Blob>], blocks: usize, match_radius_px: f64) -> Result<Vec<DecodedBlock>, CalibrateError> {
    let bits = block_frame_bits(blocks);
    if bit_frames.len() != bits {
        return Err(CalibrateError::invalid("bit_frames", format!("{} frames for {blocks} blocks, {bits} needed", bit_frames.len())));
    }
    if !(match_radius_px > 0.0) {
        return Err(CalibrateError::invalid("match_radius_px", "must be positive"));
    }
    let near = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) <= match_radius_px;
    let mut decoded: Vec<DecodedBlock> = Vec::new();
    let mut codes = Vec::new();
    for blob in all_lit {
        let mut code = 0usize;
        let (mut sx, mut sy, mut n) = (blob.centroid_px[0], blob.centroid_px[1], 1usize);
        for (b, frame) in bit_frames.iter().enumerate() {
            if let Some(m) = frame.iter().find(|m| near(&m.centroid_px, &blob.centroid_px)) {
                code |= 1 << b;
                (sx, sy, n) = (sx + m.centroid_px[0], sy + m.centroid_px[1], n + 1);
            }
        }
        codes.push(code);
        decoded.push(DecodedBlock { block: code, centroid_px: [sx / n as f64, sy / n as f64], frames: n });
    }
    let unique = |c: usize| codes.iter().filter(|k| **k == c).count() == 1;
    Ok(decoded.into_iter().filter(|d| d.block < blocks && unique(d.block)).collect())
}

/// Frames of the binary code for `blocks` blocks (besides the frame that lights all).
pub fn block_frame_bits(blocks: usize) -> usize {
    let mut bits = 0;
    while (1usize << bits) < blocks {
        bits += 1;
    }
    bits
}

/// Whether bit frame `bit` lights block `block`.
pub fn block_lit_in_frame(block: usize, bit: usize) -> bool {
    block >> bit & 1 == 1
}
