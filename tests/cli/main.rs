//! The real `vilcap` binary, run as a user runs it.

mod support;

mod calibrate;
mod control;
mod crash;
mod errors;
mod plan;
mod real_rig;
mod render;
mod report;
mod sim;
mod view;
