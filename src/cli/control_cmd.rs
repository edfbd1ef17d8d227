//! `vilcap pause|stop|abort|halt RUN`: ask the process running a capture to act.

use crate::cli::args::ControlArgs;
use crate::cli::exit::NotApplicable;
use anyhow::{Context, Result};
use std::process::ExitCode;
use vilcap::engine::{send_to_file, ControlAction, ControlRequest};
use vilcap::records::{read_manifest, RunDir};
use vilcap::runner::is_live;

pub fn run(action: ControlAction, args: &ControlArgs) -> Result<ExitCode> {
    let run = RunDir::open(&args.run)?;
    if !is_live(&run) {
        let state = read_manifest(&run).map(|m| format!("{:?}", m.state).to_lowercase()).unwrap_or_else(|_| "unknown".into());
        return Err(NotApplicable(format!(
            "{}: no process is running this run (its state is {state}); nothing to {}",
            run.path.display(),
            action.name()
        ))
        .into());
    }
    send_to_file(&run.control_path(), &ControlRequest::new(action, &args.reason))
        .with_context(|| format!("writing {}", run.control_path().display()))?;
    println!("asked {} to {} ({})", run.path.display(), action.name(), args.reason);
    Ok(ExitCode::SUCCESS)
}
