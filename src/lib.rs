//! vilcap: a controller for robotic virtual-illumination capture.
//!
//! The library holds everything but argument parsing: sequences and plans, the
//! capture engine, run records, benchmarks. The `vilcap` binary is a thin shell.

pub mod bench;
pub mod crash;
pub mod embedded;
pub mod engine;
pub mod plan;
pub mod plan_windows;
pub mod probe_frames;
pub mod real_cameras;
pub mod real_devices;
pub mod records;
pub mod rig_state;
pub mod runner;
pub mod slf_render;
pub mod slf_stream;
pub mod twin_devices;
pub mod twin_world;
pub mod wizard;
