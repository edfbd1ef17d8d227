//! An `image_u8_t` whose pixels Rust owns, so no libapriltag-utils allocator is needed
//! (Debian's apriltag.pc does not link that library) and nothing is freed by C.

use crate::error::AprilTagError;
use crate::ffi;
use crate::gray::GrayImage;

/// Row alignment libapriltag's own `image_u8_create` uses (DEFAULT_ALIGNMENT_U8 in
/// image_u8.c). The detector only needs `stride >= width`, but matching the library's
/// layout keeps its row loops on the paths it was tested with.
const STRIDE_ALIGN: usize = 96;

pub(crate) struct ImageU8 {
    header: ffi::image_u8_t,
    // Owns the bytes `header.buf` points into; never reallocated after construction.
    _buf: Vec<u8>,
}

impl ImageU8 {
    /// Copies `gray` (already validated) row by row into a buffer with padded rows.
    pub(crate) fn from_gray(gray: &GrayImage) -> Result<Self, AprilTagError> {
        let too_large = AprilTagError::ImageTooLarge {
            width: gray.width,
            height: gray.height,
        };
        let width = gray.width as usize;
        let height = gray.height as usize;
        let stride = width.div_ceil(STRIDE_ALIGN) * STRIDE_ALIGN;
        // libapriltag computes `y * stride + x` in C int: everything must fit in i32.
        let total = stride
            .checked_mul(height)
            .filter(|&t| t <= i32::MAX as usize);
        let (Some(total), Ok(w), Ok(h), Ok(s)) = (
            total,
            i32::try_from(width),
            i32::try_from(height),
            i32::try_from(stride),
        ) else {
            return Err(too_large);
        };
        let mut buf = vec![0u8; total];
        for (dst, src) in buf
            .chunks_exact_mut(stride)
            .zip(gray.pixels.chunks_exact(width))
        {
            dst[..width].copy_from_slice(src);
        }
        let header = ffi::image_u8_t {
            width: w,
            height: h,
            stride: s,
            buf: buf.as_mut_ptr(),
        };
        Ok(Self { header, _buf: buf })
    }

    pub(crate) fn as_mut_ptr(&mut self) -> *mut ffi::image_u8_t {
        &mut self.header
    }
}
