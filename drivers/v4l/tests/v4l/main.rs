//! Integration tests of the V4L2 driver. This machine (and CI) has no `/dev/video*`
//! and cannot create one (no v4l2loopback or vivid kernel module), so everything but
//! hardware.rs runs without a device: the public conversion and format rules, and the
//! driver's behaviour where there is no device. hardware.rs streams from a real one
//! where `VILCAP_V4L2_DEVICE` names it. One test binary for the crate, so linking
//! stays cheap (build-notes.md).

mod conversion;
mod hardware;
mod no_device;
