//! `vilcap bench <area> [--accuracy|--timing]`.

use crate::cli::args::{BenchArea, BenchArgs};
use anyhow::{anyhow, Result};
use std::process::ExitCode;
use std::time::Instant;
use vilcap::bench::{run_area, Area};

pub fn run(args: &BenchArgs) -> Result<ExitCode> {
    let started = Instant::now();
    let areas: Vec<Area> = match args.area {
        BenchArea::All => Area::ALL.to_vec(),
        BenchArea::Engine => vec![Area::Engine],
        BenchArea::Twin => vec![Area::Twin],
        BenchArea::Slf => vec![Area::Slf],
        BenchArea::Illumination => vec![Area::Illumination],
        BenchArea::Drivers => vec![Area::Drivers],
        BenchArea::Calibration => vec![Area::Calibration],
    };
    let (accuracy, timing) = match (args.accuracy, args.timing) {
        (false, false) => (true, true),
        (a, t) => (a, t),
    };
    let mut failed = 0;
    for area in areas {
        println!("# {}", area.name());
        let figures = run_area(area, accuracy, timing).map_err(|e| anyhow!("bench {}: {e}", area.name()))?;
        for f in &figures {
            println!("{f}");
            if !f.passes() {
                failed += 1;
            }
        }
    }
    println!("bench_wall_secs: {:.3} s (reported)", started.elapsed().as_secs_f64());
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::from(crate::cli::exit::FAILED) })
}
