//! `dry-run`, `capture`, `resume`, `recover`: sessions of a run, with progress,
//! Ctrl-C handling and a run log.

use crate::cli::args::{CaptureArgs, Global, ResumeArgs, RunArgs, RunRef};
use crate::cli::exit;
use crate::cli::load::{check_twin_world, load_plan};
use crate::cli::logging;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::mpsc::Sender;
use std::time::{Duration, Instant};
use vilcap::engine::{send_to_file, ControlAction, ControlInbox, ControlRequest, PauseBehavior};
use vilcap::plan::summary::hms;
use vilcap::records::{RealStorage, RunDir};
use vilcap::runner::{is_live, make_rig_safe, recover_run, resume_run, start_run_in, DrySimulator, RunOptions, RunResult};

/// Ctrl-C: the first asks for a pause at the next checkpoint, a second within 10 s aborts.
fn install_ctrl_c(tx: Sender<ControlRequest>) {
    let mut first: Option<Instant> = None;
    let installed = ctrlc::set_handler(move || {
        let now = Instant::now();
        let req = match first {
            Some(t) if now.duration_since(t) < Duration::from_secs(10) => {
                eprintln!("\nvilcap: second Ctrl-C: aborting (cleanup runs)");
                ControlRequest::new(ControlAction::Abort, "Ctrl-C twice")
            }
            _ => {
                first = Some(now);
                eprintln!("\nvilcap: Ctrl-C: pausing at the next checkpoint (Ctrl-C again within 10 s aborts)");
                ControlRequest::new(ControlAction::Pause, "Ctrl-C")
            }
        };
        let _ = tx.send(req);
    });
    if let Err(e) = installed {
        tracing::warn!("Ctrl-C handler not installed: {e}");
    }
}

fn options(global: &Global, poses: usize) -> RunOptions {
    let inbox = ControlInbox::new();
    install_ctrl_c(inbox.sender());
    let progress = if global.quiet {
        None
    } else {
        let pb = ProgressBar::with_draw_target(Some(poses as u64), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template("{spinner} poses {pos}/{len} [{bar:30}] {elapsed} (ETA {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Some(pb)
    };
    // With nobody at a terminal to type `resume`, a paused run exits with its status.
    let pause = if std::io::stdin().is_terminal() { PauseBehavior::WaitForResume } else { PauseBehavior::Exit };
    let defaults = RunOptions::default();
    let threads = global.threads.unwrap_or(defaults.threads).max(1);
    RunOptions { pause, progress, inbox, threads, ..defaults }
}

fn report(result: &RunResult, planned_secs: f64, wall: Instant) -> ExitCode {
    let o = &result.outcome;
    println!(
        "{}: {:?} after {} pose(s) — {}\n  clock time {} ({:.3} s, cleanup included; planned to the last checkpoint {}), wall time {:.3} s\n  run folder {}",
        result.run.name,
        o.exit,
        o.poses_done,
        o.reason,
        hms(result.clock_secs),
        result.clock_secs,
        hms(planned_secs),
        wall.elapsed().as_secs_f64(),
        result.run.path.display()
    );
    if let Some(s) = result.simulator {
        println!("  simulated on {}", s.describe());
    }
    exit::for_status(o.exit)
}

fn start(sequence: Option<&std::path::Path>, name: Option<&str>, global: &Global, dry_run: bool, simulator: Option<DrySimulator>) -> Result<ExitCode> {
    let wall = Instant::now();
    let (plan, rig) = load_plan(sequence, global, dry_run)?;
    if dry_run && simulator != Some(DrySimulator::Plain) {
        check_twin_world(&rig)?;
    }
    let run = RunDir::create(&global.runs_root, name.unwrap_or(&plan.sequence_name))?;
    logging::also_to(&run.log_path());
    tracing::info!(
        "{} {} on rig {}: {} poses, {} frames, planned {}",
        if dry_run { "dry run of" } else { "capture of" },
        plan.sequence_source,
        plan.rig_name,
        plan.totals.poses,
        plan.totals.frames,
        hms(plan.totals.eta_secs)
    );
    let opts = RunOptions { dry_simulator: simulator, ..options(global, plan.totals.poses) };
    let result = start_run_in(run, &plan, &rig, dry_run, opts)?;
    Ok(report(&result, plan.totals.eta_secs, wall))
}

pub fn dry_run(args: &RunArgs, global: &Global) -> Result<ExitCode> {
    let simulator = args.plain_sim.then_some(DrySimulator::Plain);
    start(args.sequence.as_deref(), args.name.as_deref(), global, true, simulator)
}

pub fn capture(args: &CaptureArgs, global: &Global) -> Result<ExitCode> {
    start(Some(&args.sequence), args.name.as_deref(), global, false, None)
}

pub fn resume(args: &ResumeArgs, global: &Global) -> Result<ExitCode> {
    let wall = Instant::now();
    let run = RunDir::open(&args.run)?;
    if is_live(&run) {
        send_to_file(&run.control_path(), &ControlRequest::new(ControlAction::Resume, &args.reason))
            .with_context(|| format!("writing {}", run.control_path().display()))?;
        println!("asked the running process to resume {}", run.path.display());
        return Ok(ExitCode::SUCCESS);
    }
    logging::also_to(&run.log_path());
    let replayed = vilcap::engine::replay::replay(&run)?;
    let opts = options(global, replayed.plan.totals.poses);
    let result = resume_run(&run, opts)?;
    Ok(report(&result, replayed.plan.totals.eta_secs, wall))
}

pub fn recover(args: &RunRef, _global: &Global) -> Result<ExitCode> {
    let run = RunDir::open(&args.run)?;
    logging::also_to(&run.log_path());
    let report = recover_run(&run, &RealStorage)?;
    make_rig_safe(&run).context("making the rig safe")?;
    println!(
        "recovered {}: removed {} torn byte(s), {} uncommitted document(s), {} orphaned file(s){}; the rig is safe; `vilcap resume {}` continues",
        run.path.display(),
        report.torn_bytes,
        report.uncommitted_docs,
        report.orphans_removed.len(),
        if report.already_closed { " (its records were already closed)" } else { "" },
        run.path.display()
    );
    Ok(ExitCode::SUCCESS)
}
