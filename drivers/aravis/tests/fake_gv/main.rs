//! End-to-end tests against Aravis's fake GigE Vision camera (`arv-fake-gv-camera-0.8`,
//! Debian's aravis-tools), which each test starts itself on its own loopback address
//! (fake.rs); and the hardware test, which runs only where an environment variable
//! names a real camera. One test binary for the crate, so linking stays cheap
//! (build-notes.md).

mod compliance;
mod fake;
mod hardware;
mod loss;
mod refusals;
mod streaming;
mod support;
mod timeout;
