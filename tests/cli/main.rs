//! The real `vilcap` binary, run as a user runs it.

mod support;

mod control;
mod crash;
mod errors;
mod real_rig;
mod report;
mod sim;
