//! Still cameras whose frames arrive as files: a tethered camera writing into a folder
//! ([`StillFolder`], and [`FolderCamera`] for the engine's [`vilcap_api::Camera`]), or a
//! photo set imported afterwards ([`PhotoSet`]).
//!
//! - **Formats.** Raw TIFF/DNG, 8- or 16-bit, mono, RGGB CFA or RGB, decoded by the `tiff`
//!   crate into a [`vilcap_api::Frame`] with the samples as delivered; bit depth from
//!   WhiteLevel where present, else BitsPerSample; pedestal from BlackLevel. JPEG only for
//!   [`StillUse::Plain`]; a multiplexed use refuses it (tone-mapped, not linear).
//! - **EXIF** (kamadak-exif): ExposureTime, PhotographicSensitivity (ISOSpeedRatings),
//!   FNumber, DateTimeOriginal + SubSecTimeOriginal (+ OffsetTimeOriginal). A file without
//!   ExposureTime is refused unless the caller states `stated_exposure_secs`.
//! - **Completeness.** A watched file is taken once its size has settled *and* it
//!   decodes (directories, Exif IFD and strips inside the file; a JPEG's end marker).
//! - **Matching** ([`match_to_steps`]): files to plan steps by order, capture times must
//!   not go backwards, each exposure within a tolerance in stops; the best alignment
//!   tells a missing or extra file from a mismatch. See [`matcher`] and README.md.
//!
//! Every error names the file, the field and the reason ([`StillError`], [`MatchError`]).

pub mod camera;
pub mod capture_time;
pub mod error;
pub mod exif_read;
pub mod fixtures;
pub mod folder;
mod jpeg;
pub mod listing;
pub mod load;
pub mod matcher;
pub mod photo_set;
mod raw;
mod tiff_layout;

pub use camera::{FolderCamera, FolderCameraConfig, ShutterRelease};
pub use capture_time::CapturedAt;
pub use error::StillError;
pub use exif_read::{ExposureSource, StillExif};
pub use folder::{StillFolder, WatchOptions};
pub use listing::DEFAULT_EXTENSIONS;
pub use load::{load_still, read_header, LoadOptions, StillFrame, StillHeader, StillRecord, StillUse};
pub use matcher::{match_problems, match_to_steps, ExposureTolerance, MatchError, PlannedStill, StepMatch};
pub use photo_set::{ImportError, PhotoSet, PhotoSource};
