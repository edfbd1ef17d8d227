//! Bindings to Debian's libapriltag (bindgen), tag36h11 detection, tag images and
//! board descriptions.
//!
//! - [`Detector`] finds tag36h11 tags in a [`GrayImage`].
//! - [`tag_bitmap`] renders one tag as cells, exactly as libapriltag does.
//! - [`Board`] describes a grid of tags, gives its 3-D corner points and renders it.
//!
//! Pose estimation is deliberately absent: Debian's library hides the `matd_*` symbols
//! its pose code needs, and the board pose is solved elsewhere from many tags at once.

mod bitmap;
mod board;
mod board_file;
mod board_render;
mod detector;
mod error;
mod family;
mod ffi;
mod gray;
mod image_u8;
mod zarray;

pub use bitmap::{tag36h11_ncodes, tag_bitmap, TagBitmap, BLACK, WHITE};
pub use board::Board;
pub use board_render::{RenderScale, MAX_RENDER_PIXELS};
pub use detector::{Detection, Detector, DetectorConfig, MIN_SIDE_PX};
pub use error::AprilTagError;
pub use gray::GrayImage;
