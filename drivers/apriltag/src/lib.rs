//! Bindings to Debian's libapriltag (bindgen), tag36h11 detection, tag images and board descriptions
mod ffi;
