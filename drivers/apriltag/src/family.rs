//! The tag36h11 family: an owning handle to the C object (for the detector) and a
//! plain-Rust copy of its layout (for rendering tag images without touching C again).

use crate::error::AprilTagError;
use crate::ffi;
use std::ptr::NonNull;
use std::sync::OnceLock;

pub(crate) const FAMILY_NAME: &str = "tag36h11";

/// Owns one `apriltag_family_t` from `tag36h11_create`; destroyed on drop.
pub(crate) struct Tag36h11 {
    ptr: NonNull<ffi::apriltag_family_t>,
}

impl Tag36h11 {
    pub(crate) fn create() -> Result<Self, AprilTagError> {
        // SAFETY: no preconditions; returns a new heap object or NULL.
        let raw = unsafe { ffi::tag36h11_create() };
        NonNull::new(raw)
            .map(|ptr| Self { ptr })
            .ok_or(AprilTagError::Alloc {
                what: "tag36h11 family",
            })
    }

    pub(crate) fn as_ptr(&self) -> *mut ffi::apriltag_family_t {
        self.ptr.as_ptr()
    }
}

impl Drop for Tag36h11 {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from tag36h11_create and is destroyed exactly once, here.
        // Any detector using it is dropped first (Detector declares fields in that order).
        unsafe { ffi::tag36h11_destroy(self.ptr.as_ptr()) }
    }
}

// SAFETY: the family is immutable after creation and has no thread affinity; the handle
// only moves between threads together with its owner.
unsafe impl Send for Tag36h11 {}

/// What a tag image is made from, copied out of the C family.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct FamilyLayout {
    pub codes: Vec<u64>,
    /// Bit `i` of a code (counted from the most significant of `nbits`) sits at cell
    /// `(bit_x[i], bit_y[i])`, relative to the first cell of the black border.
    pub bit_x: Vec<u32>,
    pub bit_y: Vec<u32>,
    pub nbits: u32,
    /// Side of the black-bordered square, in cells (8 for tag36h11).
    pub width_at_border: u32,
    /// Side of the whole image including the white quiet ring, in cells (10).
    pub total_width: u32,
    /// True for the "standard"/"circle" layouts, whose border is white inside black.
    pub reversed_border: bool,
}

impl FamilyLayout {
    fn read(fam: &Tag36h11) -> Result<Self, AprilTagError> {
        // SAFETY: `fam` owns a live family; we only read plain fields.
        let f = unsafe { &*fam.as_ptr() };
        let bad = |what| AprilTagError::Malformed { what };
        let width_at_border =
            u32::try_from(f.width_at_border).map_err(|_| bad("width_at_border"))?;
        let total_width = u32::try_from(f.total_width).map_err(|_| bad("total_width"))?;
        if f.nbits == 0 || f.nbits > 64 || f.ncodes == 0 {
            return Err(bad("nbits/ncodes"));
        }
        if width_at_border == 0 || total_width < width_at_border || total_width > 64 {
            return Err(bad("family widths"));
        }
        if f.codes.is_null() || f.bit_x.is_null() || f.bit_y.is_null() {
            return Err(bad("family arrays"));
        }
        let nbits = f.nbits as usize;
        // SAFETY: the family's arrays are non-null and, by libapriltag's contract, hold
        // `ncodes` codes and `nbits` coordinates each; they live as long as `fam`, and
        // we copy them before it is dropped.
        let (codes, bit_x, bit_y) = unsafe {
            (
                std::slice::from_raw_parts(f.codes, f.ncodes as usize).to_vec(),
                std::slice::from_raw_parts(f.bit_x, nbits).to_vec(),
                std::slice::from_raw_parts(f.bit_y, nbits).to_vec(),
            )
        };
        // Bits may lie in the border for some families, but never outside the image.
        let border_start = (total_width - width_at_border) / 2;
        if bit_x
            .iter()
            .chain(&bit_y)
            .any(|&b| b + border_start >= total_width)
        {
            return Err(bad("bit coordinates"));
        }
        Ok(Self {
            codes,
            bit_x,
            bit_y,
            nbits: f.nbits,
            width_at_border,
            total_width,
            reversed_border: f.reversed_border,
        })
    }

    /// The tag36h11 layout, read from the C library once per process.
    pub(crate) fn tag36h11() -> Result<&'static FamilyLayout, AprilTagError> {
        static CELL: OnceLock<FamilyLayout> = OnceLock::new();
        if let Some(layout) = CELL.get() {
            return Ok(layout);
        }
        let layout = Self::read(&Tag36h11::create()?)?;
        Ok(CELL.get_or_init(|| layout))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// If the generated structs did not match Debian's library (the 3.2.0 `int` vs
    /// 3.3.0 `bool` trap), these fields would read as garbage.
    #[test]
    fn tag36h11_fields_read_as_documented() {
        let fam = Tag36h11::create().unwrap();
        // SAFETY: live family, plain field reads.
        let f = unsafe { &*fam.as_ptr() };
        assert_eq!(f.ncodes, 587);
        assert_eq!(f.nbits, 36);
        assert_eq!(f.width_at_border, 8);
        assert_eq!(f.total_width, 10);
        assert!(!f.reversed_border);
        assert_eq!(f.h, 11);
        // SAFETY: `name` is a NUL-terminated string owned by the family.
        let name = unsafe { std::ffi::CStr::from_ptr(f.name) };
        assert_eq!(name.to_str().unwrap(), FAMILY_NAME);
        let layout = FamilyLayout::read(&fam).unwrap();
        assert_eq!(layout.codes.len(), 587);
        // tag36h11's data bits fill the 6x6 interior of the 8x8 black square.
        assert!(layout
            .bit_x
            .iter()
            .chain(&layout.bit_y)
            .all(|&b| (1..=6).contains(&b)));
    }

    /// Reads the detector's defaults through the generated struct: a layout mismatch
    /// after the first `bool` (refine_edges) would shift decode_sharpening and qtp.
    #[test]
    fn detector_defaults_read_through_bindings() {
        // SAFETY: create/destroy pair; plain field reads in between.
        unsafe {
            let td = ffi::apriltag_detector_create();
            assert!(!td.is_null());
            let d = &*td;
            assert_eq!(d.nthreads, 1);
            assert_eq!(d.quad_decimate, 2.0);
            assert_eq!(d.quad_sigma, 0.0);
            assert!(d.refine_edges);
            assert_eq!(d.decode_sharpening, 0.25);
            assert!(!d.debug);
            assert_eq!(d.qtp.min_cluster_pixels, 5);
            assert_eq!(d.qtp.max_nmaxima, 10);
            assert_eq!(d.qtp.max_line_fit_mse, 10.0);
            assert_eq!(d.qtp.min_white_black_diff, 5);
            assert_eq!(d.qtp.deglitch, 0);
            ffi::apriltag_detector_destroy(td);
        }
    }
}
