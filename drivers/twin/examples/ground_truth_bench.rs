//! Preview timing and accuracy of the ground-truth renderer on the bench scene:
//!
//! ```text
//! cargo run --release -p vilcap-twin --example ground_truth_bench -- [secs SIZE] [error SIZE] [cpu SIZE]
//! ```
//!
//! With no arguments: the timing at 512² and the Preview error at 128². `cpu` renders
//! the same Preview on one thread and reports the process's CPU seconds for it (Linux),
//! a figure that another job on the machine disturbs less than wall time.

use std::time::Instant;

use vilcap_scene::mesh::builtin::default_object;
use vilcap_scene::probe::EnvRotation;
use vilcap_twin::geometry::Bvh;
use vilcap_twin::ground_truth::{
    ground_truth_preview_rel_error, ground_truth_preview_secs, preview_scene_camera, preview_scene_material, preview_scene_probe,
    render_ground_truth_with_bvh, RenderMode, RenderOptions, Surface,
};

/// User + system CPU seconds of this process so far (/proc/self/stat, 100 ticks/s).
fn cpu_secs() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which may hold spaces) start after the last ')'.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn preview_cpu_secs(size_px: u32) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let bvh = Bvh::build(&default_object())?;
    let material = preview_scene_material()?;
    let probe = preview_scene_probe(256)?;
    let env = EnvRotation::spin(0.4)?;
    let camera = preview_scene_camera(size_px)?;
    let options = RenderOptions { mode: RenderMode::Preview, threads: 1, ..RenderOptions::default() };
    let mut best = (f64::INFINITY, f64::INFINITY);
    for _ in 0..2 {
        let (t, c) = (Instant::now(), cpu_secs());
        render_ground_truth_with_bvh(&bvh, Surface::Material(&material), &probe, &env, &camera, &options, None)?;
        best = (best.0.min(t.elapsed().as_secs_f64()), best.1.min(cpu_secs() - c));
    }
    Ok(best)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let jobs: Vec<(String, u32)> = if args.is_empty() {
        vec![("secs".into(), 512), ("error".into(), 128)]
    } else {
        args.chunks(2).map(|c| (c[0].clone(), c.get(1).and_then(|s| s.parse().ok()).unwrap_or(128))).collect()
    };
    for (what, size_px) in jobs {
        let t = Instant::now();
        match what.as_str() {
            "secs" => println!("preview timing {size_px}²: {:?}", ground_truth_preview_secs(size_px)?),
            "error" => println!("preview vs reference {size_px}²: {:?}", ground_truth_preview_rel_error(size_px)?),
            "cpu" => {
                let (wall, cpu) = preview_cpu_secs(size_px)?;
                println!("preview {size_px}² on one thread: {wall:.3} s wall, {cpu:.2} s CPU");
            }
            other => return Err(format!("unknown figure {other:?}: secs, error or cpu").into()),
        }
        println!("  ({:.2} s wall)", t.elapsed().as_secs_f64());
    }
    Ok(())
}
