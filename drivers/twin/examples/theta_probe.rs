use vilcap_twin::rig::{checks, RigRenderOptions};
fn main() {
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let o = RigRenderOptions { cut_opening_angle_rad: args[0], cut_lobe_opening_fraction: args[1], cut_edge_opening_rad: args[2], ..RigRenderOptions::default() };
    let t = checks::frame_timing(1024, 768, 4, &o).unwrap();
    eprintln!("setup {:.0} ms per frame {:.1} ms entries/pt {:.0}", t.pose_setup_ms, t.per_frame_render_ms, t.mean_nodes_per_point);
    if args.len() > 3 {
        let c = checks::render_vs_reference_check(&o).unwrap();
        eprintln!("rel {:.5} sigma {:.3} cases {:?}", c.render_rel_error_vs_reference, c.render_error_vs_reference_sigma, c.cases.iter().map(|c| (c.rel_error, c.sigma_error)).collect::<Vec<_>>());
    }
}
