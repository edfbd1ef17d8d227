//! `vilcap plan SEQ`: print the plan without touching hardware.

use crate::cli::args::{Global, PlanArgs};
use crate::cli::load::load_plan;
use anyhow::Result;
use std::process::ExitCode;
use vilcap::plan::{summary, Segment};

pub fn run(args: &PlanArgs, global: &Global) -> Result<ExitCode> {
    let (plan, rig) = load_plan(args.sequence.as_deref(), global, !args.capture)?;
    print!("{}", summary(&plan));
    // What a probe plan lights, where the rig's [world] says where the screen is.
    if plan.probe.is_some() {
        if let Some(windows) = vilcap::plan_windows::plan_windows(&plan, &rig).map_err(|e| anyhow::anyhow!("rig {}: the probe's windows: {e}", rig.rig.name))? {
            print!("{}", windows.report());
        }
    }
    if args.steps {
        for segment in &plan.segments {
            if let Segment::Fixed { poses } = segment {
                for pose in poses {
                    println!("pose {} (starts at {:.3} s):", pose.index, pose.start.secs_f64());
                    for step in &pose.steps {
                        println!("  {}", serde_json::to_string(step)?);
                    }
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
