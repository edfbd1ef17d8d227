//! GPU tests of the headless and window projectors: one binary, run one at a time (each lavapipe
//! instance starts a thread per core). They need a GPU adapter; CI installs Mesa's
//! lavapipe, and without one they fail with a message saying so.

mod support;

mod compliance;
mod compose;
mod frame_code;
mod lifecycle;
mod readback;
mod texture;
mod window;
