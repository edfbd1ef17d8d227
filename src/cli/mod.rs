//! The `vilcap` command line: argument parsing and the commands, over the library.

pub mod args;
pub mod bench_cmd;
pub mod calibrate_cmd;
pub mod control_cmd;
pub mod devices_cmd;
pub mod exit;
pub mod export_cmd;
pub mod load;
pub mod logging;
pub mod plan_cmd;
pub mod render_cmd;
pub mod report;
pub mod run_cmd;
pub mod sim_cmd;
pub mod view_cmd;
