//! A plain row-major image, one value per photosite or pixel. The sensor works on photosites,
//! so it needs no more than size checks and indexing; `geometry` and `ground_truth` may
//! have richer images and convert at their boundary.

use super::error::SensorError;

#[derive(Debug, Clone, PartialEq)]
pub struct Image<T> {
    width: u32,
    height: u32,
    pixels: Vec<T>,
}

impl<T: Copy> Image<T> {
    /// An image from row-major pixels; refuses a size mismatch or an empty image (an empty
    /// exposure is always a caller's mistake, and would make every statistic NaN).
    pub fn new(width: u32, height: u32, pixels: Vec<T>) -> Result<Image<T>, SensorError> {
        let expected = (width as usize).saturating_mul(height as usize);
        if expected == 0 || pixels.len() != expected {
            return Err(SensorError::ImageSize { width, height, expected, found: pixels.len() });
        }
        Ok(Image { width, height, pixels })
    }

    /// Every pixel the same value.
    pub fn filled(width: u32, height: u32, value: T) -> Result<Image<T>, SensorError> {
        let n = (width as usize).checked_mul(height as usize).unwrap_or(0);
        if n == 0 {
            return Err(SensorError::ImageSize { width, height, expected: n, found: 0 });
        }
        Image::new(width, height, vec![value; n])
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    pub fn pixels(&self) -> &[T] {
        &self.pixels
    }
    pub fn into_pixels(self) -> Vec<T> {
        self.pixels
    }

    /// Pixel at column `x`, row `y`; `None` outside.
    pub fn get(&self, x: u32, y: u32) -> Option<T> {
        if x >= self.width || y >= self.height {
            return None;
        }
        self.pixels.get(y as usize * self.width as usize + x as usize).copied()
    }
}
