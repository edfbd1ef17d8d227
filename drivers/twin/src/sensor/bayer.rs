//! The colour filter array. `mosaic` turns per-pixel RGB irradiance into the one value
//! each photosite receives; `demosaic_bilinear` turns raw photosites back into RGB for
//! previews (the capture demosaics its results itself, after demultiplexing, so that
//! interpolation never mixes frames).
//!
//! RGGB layout, `(column, row)` from the top-left photosite, repeating every 2x2:
//!
//! ```text
//!         col 0  col 1
//! row 0     R      G
//! row 1     G      B
//! ```
//!
//! That is R at (0, 0), G at (1, 0) and (0, 1), B at (1, 1), as `PixelFormat::BayerRggb16`
//! and OpenCV's `BayerRG` read a frame.

use super::error::SensorError;
use super::image::Image;

/// Channel indices into an `[R, G, B]` triple.
pub const RED: usize = 0;
pub const GREEN: usize = 1;
pub const BLUE: usize = 2;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BayerPattern {
    Rggb,
}

impl BayerPattern {
    /// Which channel the photosite at column `x`, row `y` sees.
    pub fn channel_at(self, x: u32, y: u32) -> usize {
        match self {
            BayerPattern::Rggb => match (x % 2, y % 2) {
                (0, 0) => RED,
                (1, 1) => BLUE,
                _ => GREEN,
            },
        }
    }

    /// Per-photosite irradiance of an RGB irradiance image: each photosite keeps its
    /// filter's channel (the filter's transmission is folded into the channel values).
    pub fn mosaic(self, rgb: &Image<[f64; 3]>) -> Result<Image<f64>, SensorError> {
        let w = rgb.width();
        let pixels = rgb.pixels().iter().enumerate().map(|(i, p)| p[self.channel_at(i as u32 % w, i as u32 / w)]).collect();
        Image::new(w, rgb.height(), pixels)
    }

    /// Bilinear demosaic: each missing channel is the mean of the photosites of that
    /// channel in the 3x3 neighbourhood, which for RGGB is exactly the bilinear rule (two
    /// neighbours across a row or column, or four on the diagonals or the cross). Edges
    /// mirror without repeating the edge photosite, which keeps the 2x2 parity, so a
    /// mirrored neighbour has the colour the missing one would have had.
    pub fn demosaic_bilinear(self, raw: &Image<f64>) -> Result<Image<[f64; 3]>, SensorError> {
        let (w, h) = (raw.width(), raw.height());
        if w < 2 || h < 2 {
            return Err(SensorError::TooSmallToDemosaic { width: w, height: h });
        }
        let px = raw.pixels();
        let at = |x: i64, y: i64| px[mirror(y, h) as usize * w as usize + mirror(x, w) as usize];
        let mut out = Vec::with_capacity(px.len());
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let own = self.channel_at(x as u32, y as u32);
                let (mut sum, mut count) = ([0.0f64; 3], [0u32; 3]);
                for dy in -1..=1i64 {
                    for dx in -1..=1i64 {
                        if dx == 0 && dy == 0 {
                            continue;
                        }
                        // Mirrored coordinates keep the parity, so the channel follows them.
                        let c = self.channel_at(mirror(x + dx, w), mirror(y + dy, h));
                        sum[c] += at(x + dx, y + dy);
                        count[c] += 1;
                    }
                }
                let mut rgb = [0.0; 3];
                for c in 0..3 {
                    rgb[c] = if c == own { at(x, y) } else { sum[c] / count[c].max(1) as f64 };
                }
                out.push(rgb);
            }
        }
        Image::new(w, h, out)
    }
}

/// Reflect an index about the image's edges without repeating the edge (−1 → 1,
/// n → n − 2); `n` is at least 2 here, and the offset at most 1.
fn mirror(i: i64, n: u32) -> u32 {
    let n = n as i64;
    let r = if i < 0 {
        -i
    } else if i >= n {
        2 * (n - 1) - i
    } else {
        i
    };
    r.clamp(0, n - 1) as u32
}
