//! One integration-test binary for the crate (linking stays cheap).

mod board_detect;
mod board_file;
mod board_geometry;
mod board_image;
mod board_pose;
mod common;
mod detect_basics;
mod frame_gray;
