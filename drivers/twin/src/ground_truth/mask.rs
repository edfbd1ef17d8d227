//! The restricted reference's direction mask as data: which board-frame directions
//! the rig lit, on a lat-long grid in the board frame with the one convention of
//! scene/probe/convention.rs (board +z up, u = (φ + π)/2π, v = θ/π; texel (row, col)
//! covers u ∈ [col/w, (col+1)/w), v ∈ [row/h, (row+1)/h)).

use vilcap_scene::probe::{texel_direction, uv_from_direction};

use super::error::GroundTruthError;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LatLongMask {
    width: usize,
    height: usize,
    lit: Vec<bool>,
}

impl LatLongMask {
    /// `lit` row-major, `width × height` (2:1 like a probe).
    pub fn new(width: usize, height: usize, lit: Vec<bool>) -> Result<LatLongMask, GroundTruthError> {
        if height == 0 || width != 2 * height || lit.len() != width * height {
            return Err(GroundTruthError::InvalidOption {
                name: "mask shape",
                value: format!("{width} × {height}, {} entries", lit.len()),
                reason: "a lat-long mask is 2:1 with one entry per texel".into(),
            });
        }
        Ok(LatLongMask { width, height, lit })
    }

    /// Texel (row, col) is lit when `lit(direction of its centre)`.
    pub fn from_fn(width: usize, height: usize, lit: impl Fn([f64; 3]) -> bool) -> Result<LatLongMask, GroundTruthError> {
        let values = (0..width * height).map(|i| lit(texel_direction(i / width.max(1), i % width.max(1), width, height))).collect();
        Self::new(width, height, values)
    }

    /// Did the rig light board direction `d_board`? (A zero or non-finite direction:
    /// no.)
    pub fn allows(&self, d_board: [f64; 3]) -> bool {
        let Some((u, v)) = uv_from_direction(d_board) else { return false };
        let col = ((u * self.width as f64).floor() as usize).min(self.width - 1);
        let row = ((v * self.height as f64).floor() as usize).min(self.height - 1);
        self.lit[row * self.width + col]
    }

    /// The directions this mask leaves dark.
    pub fn complement(&self) -> LatLongMask {
        LatLongMask { width: self.width, height: self.height, lit: self.lit.iter().map(|l| !l).collect() }
    }

    pub fn lit_texels(&self) -> usize {
        self.lit.iter().filter(|&&l| l).count()
    }
}
