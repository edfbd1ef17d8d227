//! The detection list libapriltag returns (a `zarray_t` of detection pointers), read
//! through its fields because zarray's accessors are `static inline` in the header and
//! so have no symbol to bind.

use crate::error::AprilTagError;
use crate::ffi;
use std::ptr::NonNull;

/// Owns the list; `apriltag_detections_destroy` frees it and every detection on drop.
pub(crate) struct DetectionList(NonNull<ffi::zarray_t>);

impl DetectionList {
    pub(crate) fn new(raw: *mut ffi::zarray_t) -> Result<Self, AprilTagError> {
        NonNull::new(raw).map(Self).ok_or(AprilTagError::Alloc {
            what: "detection list",
        })
    }

    /// Borrows each detection in turn; they stay valid while `self` lives.
    pub(crate) fn iter(
        &self,
    ) -> Result<impl Iterator<Item = &ffi::apriltag_detection>, AprilTagError> {
        // SAFETY: `self` owns a live zarray; reading its header fields is fine.
        let za = unsafe { self.0.as_ref() };
        let bad = |what| AprilTagError::Malformed { what };
        if za.el_sz != std::mem::size_of::<*mut ffi::apriltag_detection>() {
            return Err(bad("detection list element size"));
        }
        let len = usize::try_from(za.size).map_err(|_| bad("negative list size"))?;
        if len > 0 && za.data.is_null() {
            return Err(bad("null list data"));
        }
        let ptrs: &[*mut ffi::apriltag_detection] = if len == 0 {
            &[]
        } else {
            // SAFETY: `data` holds `size` elements of `el_sz` bytes (checked to be a
            // pointer's size); malloc'd memory is aligned for pointers. Borrowed from
            // `self`, so it cannot outlive the list.
            unsafe { std::slice::from_raw_parts(za.data.cast(), len) }
        };
        if ptrs.iter().any(|p| p.is_null()) {
            return Err(bad("null detection"));
        }
        // SAFETY: each pointer is non-null and points to a detection owned by the list.
        Ok(ptrs.iter().map(|&p| unsafe { &*p }))
    }
}

impl Drop for DetectionList {
    fn drop(&mut self) {
        // SAFETY: the list came from apriltag_detector_detect and is destroyed once.
        unsafe { ffi::apriltag_detections_destroy(self.0.as_ptr()) }
    }
}
