//! The `vilcap` binary: parse, dispatch, and turn every error into one clear line and
//! a documented exit code (docs/exit-codes.md). No panic reaches a user unexplained.

mod cli;

use clap::Parser;
use cli::args::{Cli, Command};
use std::process::ExitCode;
use vilcap::engine::ControlAction;

fn main() -> ExitCode {
    // Before any thread exists: Mesa's software GPU wants a private runtime directory
    // and prints an error on every device it opens without one.
    vilcap_projector::ensure_runtime_dir();
    let cli = Cli::parse();
    cli::logging::init(cli.global.verbose, cli.global.quiet);
    let g = &cli.global;
    let result = match &cli.command {
        Command::Plan(a) => cli::plan_cmd::run(a, g),
        Command::DryRun(a) => cli::run_cmd::dry_run(a, g),
        Command::Capture(a) => cli::run_cmd::capture(a, g),
        Command::Resume(a) => cli::run_cmd::resume(a, g),
        Command::Recover(a) => cli::run_cmd::recover(a, g),
        Command::Pause(a) => cli::control_cmd::run(ControlAction::Pause, a),
        Command::Stop(a) => cli::control_cmd::run(ControlAction::Stop, a),
        Command::Abort(a) => cli::control_cmd::run(ControlAction::Abort, a),
        Command::Halt(a) => cli::control_cmd::run(ControlAction::Halt, a),
        Command::Report(a) => cli::report::run(a),
        Command::Devices(a) => cli::devices_cmd::run(a, g),
        Command::Bench(a) => cli::bench_cmd::run(a),
        Command::ExportScene(a) => cli::export_cmd::run(a, g),
        Command::Sim(a) => cli::sim_cmd::run(a),
        Command::Render(a) => cli::render_cmd::run(a),
        Command::View(a) => cli::view_cmd::run(a),
        Command::Calibrate(a) => cli::calibrate_cmd::run(a, g),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("vilcap: error: {e:#}");
            ExitCode::from(cli::exit::for_error(&e))
        }
    }
}
