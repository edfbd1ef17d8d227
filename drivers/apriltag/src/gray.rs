//! An 8-bit grey image owned by Rust: the input of detection and the output of rendering.

use crate::error::AprilTagError;

/// Row-major, one byte per pixel, no row padding (`pixels.len() == width * height`).
///
/// Pixel convention used throughout the crate: pixel `(x, y)` covers the square
/// `[x, x+1) × [y, y+1)`, so its centre is at `(x + 0.5, y + 0.5)`, and a corner
/// between pixels has integer coordinates. libapriltag 3.3.0 reports detections in this
/// convention up to a small measured bias: on exact renders, corner coordinates come
/// out 0.01 to 0.17 px too small (mostly 0.125) in both x and y, with `quad_decimate = 1`
/// or with decimation and `refine_edges`; about 0.5 px too small with decimation and
/// `refine_edges` off. The crate does
/// not correct it; `tests/integration/board_detect.rs` pins the number.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl GrayImage {
    /// An image of one value (e.g. 255 for white paper).
    pub fn filled(width: u32, height: u32, value: u8) -> Result<Self, AprilTagError> {
        let len = byte_len(width, height)?;
        Ok(Self {
            width,
            height,
            pixels: vec![value; len],
        })
    }

    /// Checks that `pixels` holds exactly `width * height` bytes.
    pub fn validate(&self) -> Result<(), AprilTagError> {
        let expected = byte_len(self.width, self.height)?;
        if self.pixels.len() != expected {
            return Err(AprilTagError::ImageSize {
                width: self.width,
                height: self.height,
                expected,
                actual: self.pixels.len(),
            });
        }
        Ok(())
    }

    /// The pixel at `(x, y)`, or `None` outside the image (or for inconsistent data).
    pub fn get(&self, x: u32, y: u32) -> Option<u8> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize).checked_mul(self.width as usize)? + x as usize;
        self.pixels.get(i).copied()
    }
}

/// `width * height` without overflow.
fn byte_len(width: u32, height: u32) -> Result<usize, AprilTagError> {
    (width as usize)
        .checked_mul(height as usize)
        .ok_or(AprilTagError::ImageTooLarge { width, height })
}
