//! Safe wrapper of `apriltag_detector_t` with the tag36h11 family.

use crate::error::AprilTagError;
use crate::family::Tag36h11;
use crate::ffi;
use crate::gray::GrayImage;
use crate::image_u8::ImageU8;
use crate::zarray::DetectionList;
use std::ptr::NonNull;

/// Detector settings (libapriltag's own fields, same meaning and defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorConfig {
    /// Quads are found on an image decimated by this factor (>= 1); decoding still uses
    /// full resolution. libapriltag's default is 2.
    pub quad_decimate: f32,
    /// Gaussian blur (standard deviation, pixels) before quad finding; 0 = none.
    pub quad_sigma: f32,
    /// Worker threads (>= 1).
    pub nthreads: u32,
    /// Snap quad edges to strong gradients (matters when decimating).
    pub refine_edges: bool,
    /// Sharpening of the decoded bit samples; libapriltag's default is 0.25.
    pub decode_sharpening: f64,
    /// Bit errors corrected per tag (0..=3). libapriltag's usual choice is 2; 3 costs
    /// a large lookup table for tag36h11.
    pub max_hamming: u8,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            quad_decimate: 2.0,
            quad_sigma: 0.0,
            nthreads: 1,
            refine_edges: true,
            decode_sharpening: 0.25,
            max_hamming: 2,
        }
    }
}

impl DetectorConfig {
    fn validate(&self) -> Result<(), AprilTagError> {
        let bad = |field, reason| Err(AprilTagError::InvalidConfig { field, reason });
        if !self.quad_decimate.is_finite() || self.quad_decimate < 1.0 {
            return bad("quad_decimate", "must be finite and >= 1");
        }
        if !self.quad_sigma.is_finite() {
            return bad("quad_sigma", "must be finite");
        }
        if self.nthreads == 0 || self.nthreads > 256 {
            return bad("nthreads", "must be in 1..=256");
        }
        if !self.decode_sharpening.is_finite() || self.decode_sharpening < 0.0 {
            return bad("decode_sharpening", "must be finite and >= 0");
        }
        if self.max_hamming > 3 {
            return bad("max_hamming", "libapriltag corrects at most 3 bits");
        }
        Ok(())
    }
}

/// One detected tag, copied out of libapriltag.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    pub id: u32,
    /// Bit errors corrected (0 = exact code).
    pub hamming: u32,
    /// Mean difference between sampled bit intensities and the decision threshold;
    /// higher is more confident.
    pub decision_margin: f32,
    /// Centre of the tag (the homography's image of the tag centre), pixels.
    pub center_px: [f64; 2],
    /// Outer corners of the black border, pixels (convention: see [`GrayImage`]).
    ///
    /// Order is libapriltag's: counter-clockwise as seen on screen (y down). For a tag
    /// upright in the image that is bottom-left, bottom-right, top-right, top-left; in
    /// the tag's own frame (x right, y down, half side h) the corners are
    /// (-h, +h), (+h, +h), (+h, -h), (-h, -h). [`crate::Board::tag_corners_m`] uses the
    /// same order.
    pub corners_px: [[f64; 2]; 4],
}

/// A tag36h11 detector. Not shareable between threads at once (`detect` takes
/// `&mut self`), but it may move between threads.
pub struct Detector {
    // Field order matters: the detector holds a pointer to the family, so it is
    // destroyed first (Rust drops fields in declaration order).
    raw: RawDetector,
    _family: Tag36h11,
}

struct RawDetector(NonNull<ffi::apriltag_detector_t>);

impl Drop for RawDetector {
    fn drop(&mut self) {
        // SAFETY: the pointer came from apriltag_detector_create and is destroyed once.
        // This also frees its worker pool; it does not free the families it refers to.
        unsafe { ffi::apriltag_detector_destroy(self.0.as_ptr()) }
    }
}

// SAFETY: the detector (and its worker pool) has no thread affinity; `&mut self` on
// `detect` keeps two threads from using it at once.
unsafe impl Send for Detector {}

impl Detector {
    pub fn new(config: &DetectorConfig) -> Result<Self, AprilTagError> {
        config.validate()?;
        let family = Tag36h11::create()?;
        // SAFETY: no preconditions; returns a new detector or NULL.
        let raw = NonNull::new(unsafe { ffi::apriltag_detector_create() })
            .map(RawDetector)
            .ok_or(AprilTagError::Alloc { what: "detector" })?;
        // SAFETY: `raw` is a live detector we own exclusively; these are plain fields.
        unsafe {
            let td = &mut *raw.0.as_ptr();
            td.quad_decimate = config.quad_decimate;
            td.quad_sigma = config.quad_sigma;
            td.nthreads = config.nthreads as i32;
            td.refine_edges = config.refine_edges;
            td.decode_sharpening = config.decode_sharpening;
        }
        // SAFETY: both pointers are live. The family outlives the detector (field order
        // in `Detector`). On allocation failure the C code aborts; it has no error path.
        unsafe {
            ffi::apriltag_detector_add_family_bits(
                raw.0.as_ptr(),
                family.as_ptr(),
                i32::from(config.max_hamming),
            )
        };
        Ok(Self {
            raw,
            _family: family,
        })
    }

    /// Finds tag36h11 tags in `gray`. The order of the result is the library's.
    pub fn detect(&mut self, gray: &GrayImage) -> Result<Vec<Detection>, AprilTagError> {
        gray.validate()?;
        // Nothing fits in an image this small, and libapriltag's decimation and
        // segmentation are not written for images of a few pixels: answer here.
        if gray.width < MIN_SIDE_PX || gray.height < MIN_SIDE_PX {
            return Ok(Vec::new());
        }
        let mut image = ImageU8::from_gray(gray)?;
        // SAFETY: the detector is live and used by this thread only (&mut self); `image`
        // describes a buffer of `stride * height` bytes that outlives the call.
        let list =
            unsafe { ffi::apriltag_detector_detect(self.raw.0.as_ptr(), image.as_mut_ptr()) };
        // Takes ownership at once, so the list is destroyed on every path below.
        let list = DetectionList::new(list)?;
        let detections: Result<Vec<_>, _> = list.iter()?.map(copy_detection).collect();
        // The C detections are freed only after every one has been copied.
        drop(list);
        detections
    }
}

/// The smallest image side handed to libapriltag: a tag36h11 tag with its quiet ring is
/// 10 cells, so nothing smaller can hold one at a pixel per cell.
pub const MIN_SIDE_PX: u32 = 10;

fn copy_detection(d: &ffi::apriltag_detection) -> Result<Detection, AprilTagError> {
    let bad = |what| AprilTagError::Malformed { what };
    Ok(Detection {
        id: u32::try_from(d.id).map_err(|_| bad("negative tag id"))?,
        hamming: u32::try_from(d.hamming).map_err(|_| bad("negative hamming"))?,
        decision_margin: d.decision_margin,
        center_px: d.c,
        corners_px: d.p,
    })
}
