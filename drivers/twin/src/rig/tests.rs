//! Tests of the rig renderer: the figures' bounds, the screen-light equations, the
//! footprints, validation and determinism.

use super::checks::*;
use super::*;
use vilcap_scene::calibration::ScreenGeometry;

#[test]
fn form_factor_matches_the_closed_form_irradiance() {
    let c = form_factor_check().unwrap();
    eprintln!("{c:?}");
    assert!(c.pixels > 500, "{c:?}");
    assert!(c.form_factor_rel_error < c.bound_rel, "{c:?}");
}

#[test]
fn mirror_spot_lands_where_the_analytic_specular_point_says() {
    let c = mirror_reflection_check().unwrap();
    eprintln!("{c:?}");
    assert!(c.spot_size_px < 0.1, "{c:?}");
    assert!(c.mirror_reflection_error_px < MIRROR_POSITION_BOUND_PX, "{c:?}");
    assert!(c.mirror_flux_rel_error < MIRROR_FLUX_BOUND_REL, "{c:?}");
}

#[test]
fn fast_render_matches_the_brute_force_reference() {
    let c = render_vs_reference_check(&RigRenderOptions::default()).unwrap();
    eprintln!("{c:?}");
    assert_eq!(c.cases.len(), 3);
    // The sparse frame walks; the dense ones use the transport cache.
    assert_eq!(c.cases.iter().map(|c| c.transport).collect::<Vec<_>>(), [false, true, true], "{c:?}");
    assert!(c.render_rel_error_vs_reference < REFERENCE_BOUND_REL, "{c:?}");
    assert!(c.render_error_vs_reference_sigma < REFERENCE_BOUND_SIGMA, "{c:?}");
}

#[test]
fn frame_timing_runs_and_reports() {
    let t = frame_timing(16, 12, 1, &RigRenderOptions::default()).unwrap();
    eprintln!("{t:?}");
    assert!(t.frame_ms.is_finite() && t.frame_ms > 0.0 && t.shading_points > 100, "{t:?}");
}

#[test]
#[ignore]
fn phase_timings() {
    use std::time::Instant;
    let t = Instant::now();
    let rig = PreparedRig::new(RigWorld::default()).unwrap();
    eprintln!("prepare {:?}", t.elapsed());
    let t = Instant::now();
    let s = rig.screen_radiance(&DriveFrame::Uniform([0.5; 3])).unwrap();
    eprintln!("screen radiance {:?}", t.elapsed());
    let t = Instant::now();
    let tree = EmitterTree::build(&s);
    eprintln!("tree {:?} levels {}", t.elapsed(), tree.levels.len());
}

#[test]
#[ignore]
fn reference_vs_theta() {
    for (t, l) in [(0.04, 0.16), (0.04, 0.1)] {
        let s = std::time::Instant::now();
        let c = render_vs_reference_check(&RigRenderOptions { opening_angle_rad: t, lobe_opening_fraction: l, ..RigRenderOptions::default() }).unwrap();
        eprintln!("θ {t} lobe {l}: {:?} in {:?}", c.cases.iter().map(|c| (c.rel_error, c.sigma_error)).collect::<Vec<_>>(), s.elapsed());
    }
}

fn small_world() -> RigWorld {
    RigWorld {
        projector: RigWorld::default_projector(64, 48).unwrap(),
        cameras: vec![RigWorld::default_camera("c", 24, 18, 0.1, [0.35, 0.92, -0.25]).unwrap()],
        object: Some(RigObject {
            mesh: vilcap_scene::mesh::builtin::uv_sphere(0.04, 16, 8),
            surface: RigSurface::Lambertian { albedo_rel: [0.7, 0.6, 0.5] },
            reference_point_board_m: [0.0; 3],
        }),
        ..RigWorld::default()
    }
}

fn field_of(e: RigError) -> String {
    match e {
        RigError::InvalidParameter { field, .. } => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn bad_world_parameters_are_refused_by_name() {
    assert!(RigWorld::default().validate().is_ok());
    let mut w = RigWorld::default();
    w.screen.panels[0].width_m = -1.0;
    assert!(field_of(w.validate().unwrap_err()).contains("width_m"));
    let mut w = RigWorld::default();
    w.projector.mixing_camera_from_projector = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert!(field_of(w.validate().unwrap_err()).contains("mixing"));
    let mut w = RigWorld::default();
    w.screen.panels.clear();
    assert!(field_of(w.validate().unwrap_err()).contains("panels"));
    let w = RigWorld { mirror_sphere: Some(MirrorSphere::chrome([0.0; 3], f64::NAN)), ..RigWorld::default() };
    assert!(field_of(w.validate().unwrap_err()).contains("radius_m"));
    let mut w = RigWorld::default();
    w.projector.response.red_rel[10] = -1.0;
    assert!(field_of(w.validate().unwrap_err()).contains("response"));
    let w = RigWorld { light_paths: LightPaths { object_interreflection: true, ..LightPaths::default() }, ..RigWorld::default() };
    assert_eq!(w.validate().unwrap_err(), RigError::NotModelled("object_interreflection"));
}

#[test]
fn bad_frames_and_options_are_refused() {
    let rig = PreparedRig::new(small_world()).unwrap();
    assert!(field_of(rig.screen_radiance(&DriveFrame::Uniform([1.5, 0.0, 0.0])).unwrap_err()).contains("drive_rgb"));
    let wrong = DriveFrame::Image { width_px: 3, height_px: 2, drive_rgb: vec![[0.0; 3]; 6] };
    assert!(matches!(rig.screen_radiance(&wrong).unwrap_err(), RigError::Size { .. }));
    let n = rig.footprints().pixels.len();
    let mut neg = vec![[0.0; 3]; n];
    neg[5] = [-1.0, 0.0, 0.0];
    assert!(field_of(rig.intended_radiance(neg).unwrap_err()).contains("radiance_rel[5]"));
    let screen = rig.intended_radiance(vec![[1.0; 3]; n]).unwrap();
    let bad = RigRenderOptions { opening_angle_rad: f64::NAN, ..RigRenderOptions::default() };
    assert!(field_of(rig.render(0, &checks_pose(), &screen, &bad).unwrap_err()).contains("opening_angle_rad"));
    assert!(field_of(rig.render(7, &checks_pose(), &screen, &RigRenderOptions::default()).unwrap_err()).contains("camera"));
}

fn checks_pose() -> nalgebra::Isometry3<f64> {
    nalgebra::Isometry3::translation(0.002, 0.0, 0.0)
}

#[test]
fn footprints_tile_the_screen_and_carry_keystone() {
    // Without camera bodies the clipped footprints tile the screen exactly.
    let bare = PreparedRig::new(RigWorld::bare()).unwrap();
    let area: f64 = bare.footprints().pixels.iter().flatten().map(|f| f.area_m2).sum();
    let p = &bare.world().screen.panels[0];
    assert!((area / (p.width_m * p.height_m) - 1.0).abs() < 1e-9, "lit area {area}");
    // Some pixels miss (the projector overscans).
    let missing = bare.footprints().pixels.iter().filter(|f| f.is_none()).count();
    assert!(missing > 1000, "{missing}");
    // The default rig's camera bodies shadow part of the screen.
    let rig = PreparedRig::new(RigWorld::default()).unwrap();
    let fp = rig.footprints();
    let shadowed: f64 = fp.pixels.iter().flatten().map(|f| f.area_m2).sum();
    assert!(shadowed < area - 0.005, "{shadowed} vs {area}");
    // Keystone: the projector looks down, so bottom footprints are larger than top ones.
    let (top, bottom) = (bare.footprints().at(512, 50).unwrap(), bare.footprints().at(512, 650).unwrap());
    assert!(bottom.full_area_m2 > 1.3 * top.full_area_m2, "{} vs {}", top.full_area_m2, bottom.full_area_m2);
    // G = ρ Ā / A: ρ recovered from G is the textured reflectance, within its bounds.
    let r = &rig.world().screen.reflectance;
    for (g, f) in rig.flat_field().iter().zip(&fp.pixels) {
        if let Some(f) = f {
            let rho = g * f.full_area_m2 / fp.mean_full_area_m2;
            assert!(rho >= r.mean_rel * (1.0 - r.texture_amplitude_rel) - 1e-12 && rho <= r.mean_rel * (1.0 + r.texture_amplitude_rel) + 1e-12);
        } else {
            assert_eq!(*g, 0.0);
        }
    }
    // The texture is not smooth: neighbouring fine cells differ.
    let rho: Vec<f64> = (0..20).map(|i| reflectance_at(r, 0, [i as f64 * r.fine_cell_m, 0.0])).collect();
    assert!(rho.windows(2).filter(|w| w[0] != w[1]).count() > 15);
}

#[test]
fn screen_radiance_follows_g_m_black_and_flare() {
    let mut world = small_world();
    world.screen.spreading.enabled = false;
    let rig = PreparedRig::new(world).unwrap();
    let p = &rig.world().projector;
    let (w, n) = (rig.footprints().width_px, rig.footprints().pixels.len());
    let mut drive = vec![[0.0; 3]; n];
    let lit = (24 * w + 32) as usize;
    drive[lit] = [0.6, 0.3, 0.9];
    let screen = rig.screen_radiance(&DriveFrame::Image { width_px: w, height_px: 48, drive_rgb: drive.clone() }).unwrap();
    use vilcap_scene::calibration::Channel;
    let gv = [p.response.forward(Channel::Red, 0.6), p.response.forward(Channel::Green, 0.3), p.response.forward(Channel::Blue, 0.9)];
    let m = p.mixing_camera_from_projector;
    let mg: [f64; 3] = [0, 1, 2].map(|r| (0..3).map(|c| m[r][c] * gv[c]).sum());
    let black: [f64; 3] = [0, 1, 2].map(|r| (0..3).map(|c| m[r][c] * p.black_leak_rel[c]).sum());
    let flare = mg.map(|v| v / n as f64 * p.flare.fraction_rel);
    let g = rig.flat_field()[lit];
    for c in 0..3 {
        let want = g * (mg[c] + black[c] + flare[c]);
        assert!((screen.radiance_rel[lit][c] - want).abs() < 1e-12 * want, "channel {c}");
    }
    // A dark pixel shows black + flare; switching flare off leaves only black.
    let dark = (10 * w + 10) as usize;
    let gd = rig.flat_field()[dark];
    assert!(gd > 0.0);
    assert!((screen.radiance_rel[dark][1] - gd * (black[1] + flare[1])).abs() < 1e-15);
    let mut world = small_world();
    world.screen.spreading.enabled = false;
    world.projector.flare.enabled = false;
    world.projector.black_enabled = false;
    let rig2 = PreparedRig::new(world).unwrap();
    let s2 = rig2.screen_radiance(&DriveFrame::Image { width_px: w, height_px: 48, drive_rgb: drive }).unwrap();
    assert_eq!(s2.radiance_rel[dark], [0.0; 3]);
    // g has a knee: the lowest drive levels show nothing.
    assert_eq!(p.response.forward(Channel::Green, 2.0 / 255.0), 0.0);
    assert!(p.response.forward(Channel::Green, 4.0 / 255.0) > 0.0);
}

#[test]
fn spreading_moves_light_to_neighbours_and_keeps_its_sum() {
    let mut world = small_world();
    world.projector.flare.enabled = false;
    world.projector.black_enabled = false;
    let rig = PreparedRig::new(world).unwrap();
    let w = rig.footprints().width_px;
    let mut drive = vec![[0.0; 3]; rig.footprints().pixels.len()];
    drive[(24 * w + 32) as usize] = [1.0; 3];
    let s = rig.screen_radiance(&DriveFrame::Image { width_px: w, height_px: 48, drive_rgb: drive }).unwrap();
    let centre = s.radiance_rel[(24 * w + 32) as usize][0];
    let next = s.radiance_rel[(24 * w + 33) as usize][0];
    assert!(next > 0.0 && next < centre);
    let g = rig.flat_field()[(24 * w + 32) as usize] * rig.world().projector.mixing_camera_from_projector[0].iter().sum::<f64>();
    let total: f64 = s.radiance_rel.iter().map(|v| v[0]).sum();
    assert!((total / g - 1.0).abs() < 0.02, "{total} vs {g}");
}

#[test]
fn corner_screen_has_two_panels_split_by_the_true_fold() {
    let mut world = RigWorld::bare();
    world.screen = ScreenConfig::corner(0.7, 0.91, 1.1, std::f64::consts::FRAC_PI_2);
    world.projector = RigWorld::default_projector(128, 96).unwrap();
    let rig = PreparedRig::new(world).unwrap();
    let fp = rig.footprints();
    let counts = [0u8, 1].map(|k| fp.pixels.iter().flatten().filter(|f| f.panel == k).count());
    assert!(counts[0] > 1000 && counts[1] > 1000, "{counts:?}");
    let cal = rig.true_calibration(&TruthOptions::default()).unwrap();
    let geometry = cal.screen.as_ref().unwrap();
    let (mut agree, mut total) = (0, 0);
    for y in 0..fp.height_px {
        for x in 0..fp.width_px {
            if let Some(f) = fp.at(x, y) {
                total += 1;
                agree += usize::from(geometry.plane_of(nalgebra::Point2::new(x as f64, y as f64)) == f.panel as usize);
            }
        }
    }
    assert!(agree as f64 > 0.99 * total as f64, "{agree} of {total}");
}

#[test]
fn true_calibration_validates_and_reproduces_the_screen_points() {
    let rig = PreparedRig::new(small_world()).unwrap();
    let cal = rig.true_calibration(&TruthOptions { dense_screen_map: true, ..TruthOptions::default() }).unwrap();
    let geometry = cal.screen.as_ref().unwrap();
    let fp = rig.footprints();
    let mut checked = 0;
    for y in 2..fp.height_px - 2 {
        for x in 2..fp.width_px - 2 {
            let Some(f) = fp.at(x, y) else { continue };
            if f.area_m2 < f.full_area_m2 {
                continue; // clipped at the edge: its centroid is not the centre ray's hit
            }
            let planar = ScreenGeometry { dense_map: None, ..geometry.clone() };
            let s = planar.screen_point_m(nalgebra::Point2::new(x as f64, y as f64)).unwrap();
            let d = ((s.x - f.centre_m[0]).powi(2) + (s.y - f.centre_m[1]).powi(2) + (s.z - f.centre_m[2]).powi(2)).sqrt();
            assert!(d < 0.02 * f.full_area_m2.sqrt(), "pixel ({x}, {y}): {d} m");
            checked += 1;
        }
    }
    assert!(checked > 1000);
    let flat = cal.screen_flat_field.as_ref().unwrap();
    assert_eq!(flat.gain_at(20, 20).unwrap(), rig.flat_field()[(20 * fp.width_px + 20) as usize] as f32);
    let cam = cal.camera("c").unwrap();
    assert!(cam.mixing.is_some() && cam.black_level.is_some() && cam.intrinsics.is_some());
    assert_eq!(cal.projector_response.as_ref(), Some(&rig.world().projector.response));
}

#[test]
fn render_does_not_depend_on_the_thread_count() {
    let mut world = small_world();
    world.mirror_sphere = Some(MirrorSphere::chrome([0.0, 0.0, 0.07], 0.02));
    world.cameras = vec![RigWorld::default_camera("c", 24, 18, 0.2, [0.35, 0.92, -0.25]).unwrap()];
    let rig = PreparedRig::new(world).unwrap();
    let screen = rig.screen_radiance(&DriveFrame::Uniform([0.5, 0.4, 0.3])).unwrap();
    let render = |threads| {
        let o = RigRenderOptions { threads, samples_per_axis: 2, jitter: true, psf_sigma_px: Some(0.7), mirror_cells_per_axis: 2, ..RigRenderOptions::default() };
        rig.render(0, &checks_pose(), &screen, &o).unwrap()
    };
    let (a, b) = (render(1), render(3));
    assert_eq!(a, b);
    assert!(a.object_mask.iter().any(|m| *m));
    let lit = a.radiance_rel.iter().filter(|v| v[1] > 0.0).count();
    assert!(lit > 50, "{lit}");
}

#[test]
fn a_black_frame_without_black_light_renders_black() {
    let mut world = small_world();
    world.projector.black_enabled = false;
    let rig = PreparedRig::new(world).unwrap();
    let screen = rig.screen_radiance(&DriveFrame::Uniform([0.0; 3])).unwrap();
    let image = rig.render(0, &checks_pose(), &screen, &RigRenderOptions::default()).unwrap();
    assert!(image.radiance_rel.iter().all(|v| *v == [0.0; 3]));
    let mut world = small_world();
    world.projector.black_enabled = true;
    let rig = PreparedRig::new(world).unwrap();
    let screen = rig.screen_radiance(&DriveFrame::Uniform([0.0; 3])).unwrap();
    let image = rig.render(0, &checks_pose(), &screen, &RigRenderOptions::default()).unwrap();
    assert!(image.radiance_rel.iter().any(|v| v[0] > 0.0));
}

#[test]
#[ignore]
fn frame_timing_full_size() {
    let frames = std::env::var("FRAMES").ok().and_then(|v| v.parse().ok()).unwrap_or(32);
    let t = frame_timing(1024, 768, frames, &RigRenderOptions::default()).unwrap();
    eprintln!("{t:?}");
}

#[test]
#[ignore]
fn frame_timing_crop() {
    use std::sync::atomic::Ordering::Relaxed;
    let t = frame_timing(32, 24, 1, &RigRenderOptions::default()).unwrap();
    let (r, n) = (super::shade::RAYS.load(Relaxed), super::shade::NODES.load(Relaxed));
    eprintln!("{t:?} rays/pt {} nodes/pt {}", r as f64 / t.shading_points as f64, n as f64 / t.shading_points as f64);
}

#[test]
#[ignore]
fn transport_diagnostics() {
    let args: Vec<f64> = std::env::var("CUTS").unwrap_or("0.08,0.25".into()).split(',').map(|v| v.parse().unwrap()).collect();
    for p in args.chunks(2) {
        let o = RigRenderOptions { cut_opening_angle_rad: p[0], cut_lobe_opening_fraction: p[1], ..RigRenderOptions::default() };
        let s = std::time::Instant::now();
        let c = render_vs_reference_check(&o).unwrap();
        eprintln!("{p:?}: {:?} in {:?}", c.cases.iter().map(|c| (c.name, c.rel_error, c.sigma_error)).collect::<Vec<_>>(), s.elapsed());
    }
    if std::env::var("TIMING").is_ok() {
        let rig = PreparedRig::new(RigWorld::default()).unwrap();
        let _ = rig.geometry_tree();
        let mut cam = RigWorld::default_camera("c", 64, 48, 2.0 * ((384.0f64 / 3000.0) * 48.0 / 768.0).atan(), [0.35, 0.92, -0.25]).unwrap();
        cam.body = rig.world().cameras[0].body.clone();
        let mut w = rig.world().clone();
        w.cameras[0] = cam;
        let rig = PreparedRig::new(w).unwrap();
        let o = RigRenderOptions { cut_opening_angle_rad: args[0], cut_lobe_opening_fraction: args[1], ..RigRenderOptions::default() };
        let cache = rig.prepare_pose(0, &nalgebra::Isometry3::identity(), &o).unwrap();
        let st = cache.stats();
        eprintln!("{st:?} rays/pt {}", st.setup_shadow_rays as f64 / st.shading_points as f64);
        let t = std::time::Instant::now();
        let s = rig.screen_radiance(&DriveFrame::Uniform([0.5; 3])).unwrap();
        eprintln!("screen radiance {:?}", t.elapsed());
        let t = std::time::Instant::now();
        let _ = cache.render_frame(&s).unwrap();
        eprintln!("render frame {:?}", t.elapsed());
    }
}

#[test]
fn owned_pose_cache_matches_the_borrowed_one_and_the_walk() {
    let rig = std::sync::Arc::new(PreparedRig::new(small_world()).unwrap());
    let screen = rig.screen_radiance(&DriveFrame::Uniform([0.6, 0.5, 0.4])).unwrap();
    let o = RigRenderOptions::default();
    let owned: OwnedPoseCache = rig.prepare_pose_owned(0, &checks_pose(), &o).unwrap();
    let borrowed = rig.prepare_pose(0, &checks_pose(), &o).unwrap();
    assert!(owned.uses_transport(&screen));
    let (a, b) = (owned.render_frame(&screen).unwrap(), borrowed.render_frame(&screen).unwrap());
    assert_eq!(a, b);
    // The cached cut agrees with the per-frame walk to the reference bound's order.
    let walk = owned.render_with(&screen, ShadeMode::TreeWalk).unwrap();
    let (num, den) = a.radiance_rel.iter().zip(&walk.radiance_rel).fold((0.0, 0.0), |(n, d), (x, y)| (n + (0..3).map(|c| (x[c] - y[c]).powi(2)).sum::<f64>(), d + (0..3).map(|c| y[c] * y[c]).sum::<f64>()));
    assert!(den > 0.0 && (num / den).sqrt() < REFERENCE_BOUND_REL, "{}", (num / den).sqrt());
    let st = owned.stats();
    assert!(st.transport_entries > 0 && st.transport_bytes > 0 && st.shading_points > 0, "{st:?}");
    // Without the cache every frame walks.
    let off = rig.prepare_pose(0, &checks_pose(), &RigRenderOptions { transport_cache: false, ..o }).unwrap();
    assert!(!off.uses_transport(&screen));
    assert_eq!(off.render_frame(&screen).unwrap(), walk);
}

#[test]
fn transport_options_are_refused_by_name() {
    let rig = PreparedRig::new(small_world()).unwrap();
    let bad = RigRenderOptions { cut_opening_angle_rad: -1.0, ..RigRenderOptions::default() };
    assert!(field_of(rig.prepare_pose(0, &checks_pose(), &bad).err().unwrap()).contains("cut_opening_angle_rad"));
    let bad = RigRenderOptions { object_visibility_rad: f64::NAN, ..RigRenderOptions::default() };
    assert!(field_of(rig.prepare_pose(0, &checks_pose(), &bad).err().unwrap()).contains("object_visibility_rad"));
}

/// The dry-run preset at 160 × 120 (the default camera's whole view): setup and
/// frames, and its error against the reference.
#[test]
#[ignore]
fn dry_run_preset_speed_and_error() {
    let o = RigRenderOptions::dry_run();
    let t = frame_timing_with_fov(160, 120, 2.0 * (384.0f64 / 3000.0).atan(), 5, &o).unwrap();
    eprintln!("{t:?}");
    let c = render_vs_reference_check(&o).unwrap();
    eprintln!("{c:?}");
}

/// This process's user + system CPU time, ms (10 ms ticks).
fn cpu_ms() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s.rsplit_once(')').map_or("", |r| r.1).split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|v| v.parse().ok()).unwrap_or(0.0) + f.get(12).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    ticks * 10.0
}

/// Per-frame fixed cost at the default 1024 × 768 projector, by phase (a tiny camera
/// so the pose setup is short): screen radiance (Uniform, Image), moments, a frame.
#[test]
#[ignore]
fn frame_phase_timings() {
    use std::time::Instant;
    let reps: u32 = std::env::var("REPS").ok().and_then(|v| v.parse().ok()).unwrap_or(8);
    let t = frame_timing(16, 12, 1, &RigRenderOptions::default()).unwrap();
    eprintln!("16 × 12: {t:?}");
    let rig = PreparedRig::new(RigWorld::default()).unwrap();
    let _ = rig.geometry_tree();
    let (w, h) = (rig.footprints().width_px, rig.footprints().height_px);
    let image = DriveFrame::Image { width_px: w, height_px: h, drive_rgb: (0..w * h).map(|i| { let v = (i % 251) as f64 / 250.0; [v, 0.8 * v, 1.0 - v] }).collect() };
    let only = std::env::var("ONLY").unwrap_or_default();
    let time = |name: &str, f: &dyn Fn()| {
        if !name.contains(only.as_str()) {
            return;
        }
        f();
        let (mut best, t, cpu0) = (f64::INFINITY, Instant::now(), cpu_ms());
        for _ in 0..reps {
            let s = Instant::now();
            f();
            best = best.min(s.elapsed().as_secs_f64() * 1e3);
        }
        let cpu = cpu_ms() - cpu0;
        eprintln!("{name}: mean {:.2} ms, best {best:.2} ms, process CPU {:.2} ms per call", t.elapsed().as_secs_f64() * 1e3 / reps as f64, cpu / reps as f64);
    };
    time("screen_radiance Uniform", &|| { let _ = rig.screen_radiance(&DriveFrame::Uniform([0.5, 0.4, 0.3])).unwrap(); });
    time("screen_radiance Image", &|| { let _ = rig.screen_radiance(&image).unwrap(); });
    let s = rig.screen_radiance(&image).unwrap();
    time("moments", &|| { let _ = super::transport::NodeMoments::build(rig.geometry_tree(), &s, 0); });
}

/// The lit-region case of the reference check at a coarser cut: the worst pixel, and
/// per entry of its shading point's cut the approximation against the exact sum over
/// the node's pixels (CUT = θ, default 0.08).
#[test]
#[ignore]
fn lit_region_cut_diagnostic() {
    use std::sync::Arc;
    use vilcap_scene::material::Material;
    let theta: f64 = std::env::var("CUT").ok().and_then(|v| v.parse().ok()).unwrap_or(0.08);
    let material = Material::new([0.5, 0.4, 0.3], [0.04; 3], 0.2).unwrap();
    let world = RigWorld {
        projector: RigWorld::default_projector(128, 96).unwrap(),
        cameras: vec![RigWorld::default_camera("ref", 32, 24, 0.1, [0.35, 0.92, -0.25]).unwrap(), RigWorld::default_camera("other", 32, 24, 0.1, [-0.35, 0.92, 0.25]).unwrap()],
        object: Some(RigObject { mesh: vilcap_scene::mesh::builtin::uv_sphere(0.04, 32, 16), surface: RigSurface::Material(Arc::new(material)), reference_point_board_m: [0.0; 3] }),
        ..RigWorld::default()
    };
    let rig = PreparedRig::new(world).unwrap();
    let pose = super::checks::pose(0.2, 0.5, [0.004, 0.0, 0.008]);
    let (w, n) = (rig.footprints().width_px, rig.footprints().pixels.len());
    let region: Vec<[f64; 3]> = (0..n).map(|i| {
        let (x, y) = (i as u32 % w, i as u32 / w);
        if (20..60).contains(&x) && (16..40).contains(&y) { [1.0, 0.8, 0.6] } else { [0.0; 3] }
    }).collect();
    let screen = rig.intended_radiance(region).unwrap();
    let o = RigRenderOptions { cut_opening_angle_rad: theta, ..RigRenderOptions::default() };
    let cache = rig.prepare_pose(0, &pose, &o).unwrap();
    let fast = cache.render_frame(&screen).unwrap();
    let reference = cache.render_with(&screen, ShadeMode::Reference { emitter_sub_samples: 1 }).unwrap();
    let peak = reference.radiance_rel.iter().flatten().fold(0.0f64, |m, v| m.max(*v));
    let scale = 0.8 * 10000.0 / peak;
    let mut ranked: Vec<(f64, usize, usize)> = Vec::new();
    for (i, (f, r)) in fast.radiance_rel.iter().zip(&reference.radiance_rel).enumerate() {
        for c in 0..3 {
            ranked.push(((f[c] - r[c]).abs() * scale / (r[c] * scale + 25.0).sqrt(), i, c));
        }
    }
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (s, i, c) in ranked.iter().take(8) {
        eprintln!("pixel ({}, {}) ch {c}: {s:.3} σ, fast {:.5e} ref {:.5e} ({:.0} e)", i % 32, i / 32, fast.radiance_rel[*i][*c], reference.radiance_rel[*i][*c], reference.radiance_rel[*i][*c] * scale);
    }
    let (_, i, c) = ranked[0];
    let (k, sp) = cache.debug_point((i % 32) as u32, (i / 32) as u32).unwrap();
    eprintln!("point {k}: pos {:?} n {:?}", sp.position_m, sp.normal);
    let t = cache.debug_transport().unwrap();
    let tree = rig.geometry_tree();
    let moments = super::transport::NodeMoments::build(tree, &screen, 1);
    let scene = rig.pose_scene(&pose);
    let (nodes, leaves) = t.range(k);
    let mut rows = Vec::new();
    let mut covered = vec![false; n];
    for e in nodes {
        let idx = t.node_index[e];
        let panel = &tree.panels[0];
        let (l, lv) = panel.levels.iter().enumerate().skip(1).find(|(_, lv)| lv.base <= idx && idx < lv.base + lv.width * lv.height).unwrap();
        let j = idx - lv.base;
        let (nx, ny) = (j % lv.width, j / lv.width);
        let kern = t.node_kernel[e];
        let m = moments.values[idx as usize];
        let approx = kern[c] * m[c] + kern[3 + 2 * c] * m[3 + 2 * c] + kern[4 + 2 * c] * m[4 + 2 * c];
        let size = 1u32 << l;
        let mut only = vec![[0.0; 3]; n];
        for py in ny * size..((ny + 1) * size).min(96) {
            for px in nx * size..((nx + 1) * size).min(w) {
                let q = (py * w + px) as usize;
                only[q] = screen.radiance_rel[q];
                covered[q] = true;
            }
        }
        if only.iter().all(|v| v[c] == 0.0) {
            continue;
        }
        let exact = super::shade::shade_reference(&scene, &rig.intended_radiance(only).unwrap(), sp, 1)[c];
        let node = lv.nodes[j as usize];
        let d = super::vecm::sub(node.centroid_m, sp.position_m);
        let dist = super::vecm::norm(d);
        let h = super::vecm::dot(sp.normal, d);
        rows.push((approx as f64 - exact, l, nx, ny, node.radius_m / dist, h / node.radius_m, approx, exact));
    }
    let mut leaf_sum = 0.0;
    for e in leaves {
        let q = t.leaf_index[e] as usize;
        covered[q] = true;
        leaf_sum += f64::from(t.leaf_kernel[e][c]) * screen.radiance_rel[q][c];
    }
    let mut rest = vec![[0.0; 3]; n];
    for q in 0..n {
        if !covered[q] {
            rest[q] = screen.radiance_rel[q];
        }
    }
    let missing = super::shade::shade_reference(&scene, &rig.intended_radiance(rest).unwrap(), sp, 1)[c];
    rows.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    let total_err: f64 = rows.iter().map(|r| r.0).sum();
    eprintln!("entries {} (nodes with light {}), leaves {}, leaf sum {leaf_sum:.4e}, light not in the cut {missing:.4e}, Σ node error {total_err:.4e}", t.range(k).0.len(), rows.len(), t.range(k).1.len());
    for r in rows.iter().take(12) {
        eprintln!("  err {:+.3e}: level {} ({}, {}) ρ/d {:.4} h/r {:+.2} approx {:.4e} exact {:.4e}", r.0, r.1, r.2, r.3, r.4, r.5, r.6, r.7);
    }
}

/// The tabulated, f32-spread screen radiance against the direct f64 formula
/// (radiance.rs, spread.rs), and a uniform frame against the same drive as an image.
#[test]
fn screen_radiance_tables_match_the_direct_formula() {
    use vilcap_scene::calibration::Channel;
    let rig = PreparedRig::new(small_world()).unwrap();
    let fp = rig.footprints();
    let (w, h, n) = (fp.width_px as usize, fp.height_px as usize, fp.pixels.len());
    let drive: Vec<[f64; 3]> = (0..n).map(|i| [((i * 37) % 101) as f64 / 100.0, ((i * 11) % 53) as f64 / 52.0, if (i / w) % 7 < 3 { 1.0 } else { 0.0 }]).collect();
    let got = rig.screen_radiance(&DriveFrame::Image { width_px: w as u32, height_px: h as u32, drive_rgb: drive.clone() }).unwrap();
    let p = &rig.world().projector;
    let m = p.mixing_camera_from_projector;
    let ch = [Channel::Red, Channel::Green, Channel::Blue];
    let mv = |v: [f64; 3]| -> [f64; 3] { std::array::from_fn(|r| (0..3).map(|c| m[r][c] * v[c]).sum()) };
    let light: Vec<[f64; 3]> = drive.iter().map(|v| mv(std::array::from_fn(|c| p.response.forward(ch[c], v[c])))).collect();
    let mean: [f64; 3] = std::array::from_fn(|c| light.iter().map(|l| l[c]).sum::<f64>() / n as f64);
    let black = mv(p.black_leak_rel);
    let raw: Vec<[f64; 3]> = light.iter().zip(rig.flat_field()).map(|(l, g)| std::array::from_fn(|c| g * (l[c] + black[c] + p.flare.fraction_rel * mean[c]))).collect();
    // Direct f64 spreading (one panel): 2-D Gaussian of the masked light over the mask.
    let s = &rig.world().screen.spreading;
    let sigma = s.sigma_m / fp.mean_full_area_m2.sqrt();
    let r = (3.0 * sigma).ceil() as i64;
    let k: Vec<f64> = (-r..=r).map(|i| (-0.5 * (i as f64 / sigma).powi(2)).exp()).collect();
    let worst = (0..n).filter(|i| fp.pixels[*i].is_some()).map(|i| {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        let (mut acc, mut norm) = ([0.0; 3], 0.0);
        for dy in -r..=r {
            for dx in -r..=r {
                let (xx, yy) = (x + dx, y + dy);
                if xx < 0 || yy < 0 || xx >= w as i64 || yy >= h as i64 || fp.pixels[(yy * w as i64 + xx) as usize].is_none() {
                    continue;
                }
                let kv = k[(dx + r) as usize] * k[(dy + r) as usize];
                let q = (yy * w as i64 + xx) as usize;
                norm += kv;
                for c in 0..3 {
                    acc[c] += kv * raw[q][c];
                }
            }
        }
        (0..3).map(|c| ((1.0 - s.fraction_rel) * raw[i][c] + s.fraction_rel * acc[c] / norm - got.radiance_rel[i][c]).abs() / raw[i][c].max(1e-3)).fold(0.0, f64::max)
    }).fold(0.0, f64::max);
    assert!(worst < 1e-6, "{worst}");
    // A uniform frame is the image frame of one drive value.
    let v = [0.5, 0.4, 0.3];
    let uniform = rig.screen_radiance(&DriveFrame::Uniform(v)).unwrap();
    let image = rig.screen_radiance(&DriveFrame::Image { width_px: w as u32, height_px: h as u32, drive_rgb: vec![v; n] }).unwrap();
    for (a, b) in uniform.radiance_rel.iter().zip(&image.radiance_rel) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-6 * a[c].max(1e-6), "{a:?} vs {b:?}");
        }
    }
}

/// A baffle's intercepted pixels (the frame code's cells): their G is gone (halved where
/// half covered), their light never reaches the screen, yet it is in the flare.
#[test]
fn intercepted_pixels_put_no_light_on_the_screen() {
    use vilcap_scene::calibration::Channel;
    let full = InterceptedRect { x0_px: 28.0, y0_px: 20.0, x1_px: 36.0, y1_px: 24.0 };
    let edge = InterceptedRect { x0_px: 40.5, y0_px: 30.0, x1_px: 42.0, y1_px: 31.0 };
    let blocked_world = |spreading: bool, flare: bool| {
        let mut w = small_world();
        w.screen.spreading.enabled = spreading;
        w.projector.flare.enabled = flare;
        w.projector.intercepted = vec![full, edge];
        PreparedRig::new(w).unwrap()
    };
    let open = PreparedRig::new(small_world()).unwrap();
    let rig = blocked_world(true, true);
    let w = rig.footprints().width_px as usize;
    let n = rig.footprints().pixels.len();
    let wholly = |i: usize| ((28..36).contains(&(i % w)) && (20..24).contains(&(i / w))) || i == 30 * w + 41;
    assert!(open.flat_field()[21 * w + 30] > 0.0 && open.flat_field()[30 * w + 40] > 0.0, "the cells are on the screen");
    for (i, (g_open, g)) in open.flat_field().iter().zip(rig.flat_field()).enumerate() {
        let want = if wholly(i) { 0.0 } else if i == 30 * w + 40 { 0.5 * g_open } else { *g_open };
        assert_eq!(*g, want, "pixel ({}, {})", i % w, i / w);
    }

    // Without spreading, a wholly intercepted pixel's screen stays dark under white
    // (its black leak is caught too).
    let s = blocked_world(false, true).screen_radiance(&DriveFrame::Uniform([1.0; 3])).unwrap();
    assert_eq!(s.radiance_rel[21 * w + 30], [0.0; 3]);
    assert!(s.radiance_rel[19 * w + 30][1] > 0.0);

    // Driving the intercepted pixels changes the screen only through the flare: not at
    // all with the flare off (spreading on), by G k Δmean with it on.
    let frame = |d: f64| DriveFrame::Image { width_px: w as u32, height_px: (n / w) as u32, drive_rgb: (0..n).map(|i| if wholly(i) { [d; 3] } else { [0.4, 0.5, 0.6] }).collect() };
    let no_flare = blocked_world(true, false);
    let (dark, lit) = (no_flare.screen_radiance(&frame(0.0)).unwrap(), no_flare.screen_radiance(&frame(1.0)).unwrap());
    assert_eq!(dark.radiance_rel, lit.radiance_rel);
    let flared = blocked_world(false, true);
    let (dark, lit) = (flared.screen_radiance(&frame(0.0)).unwrap(), flared.screen_radiance(&frame(1.0)).unwrap());
    let p = &flared.world().projector;
    let m = p.mixing_camera_from_projector;
    let ch = [Channel::Red, Channel::Green, Channel::Blue];
    let light = |d: f64| -> [f64; 3] { std::array::from_fn(|r| (0..3).map(|c| m[r][c] * p.response.forward(ch[c], d)).sum()) };
    let wholly_count = (0..n).filter(|i| wholly(*i)).count() as f64;
    let dmean: [f64; 3] = std::array::from_fn(|c| wholly_count * (light(1.0)[c] - light(0.0)[c]) / n as f64);
    let mut moved = 0;
    for (i, (a, b)) in dark.radiance_rel.iter().zip(&lit.radiance_rel).enumerate() {
        let g = flared.flat_field()[i];
        for c in 0..3 {
            let want = g * p.flare.fraction_rel * dmean[c];
            assert!((b[c] - a[c] - want).abs() <= 1e-12 * a[c].max(1e-9), "pixel {i} channel {c}: {} vs {want}", b[c] - a[c]);
            moved += usize::from(want > 0.0);
        }
    }
    assert!(moved > 1000, "{moved}");
}

#[test]
fn an_intercepted_rectangle_must_be_a_rectangle() {
    let mut w = small_world();
    w.projector.intercepted = vec![InterceptedRect { x0_px: 5.0, y0_px: 0.0, x1_px: 2.0, y1_px: 1.0 }];
    assert_eq!(field_of(w.validate().unwrap_err()), "projector.intercepted[0]");
}

#[test]
fn a_corner_screens_walls_light_each_other_as_the_exact_sum_says() {
    let c = crate::rig::checks::interwall_check().unwrap();
    eprintln!("{c:?}");
    assert!(c.samples > 50, "{c:?}");
    assert!(c.interwall_rel_error < crate::rig::checks::INTERWALL_BOUND_REL, "{c:?}");
    // A 90° corner of white walls adds a few per cent; each further order less again.
    assert!(c.second_order_share > 0.01 && c.second_order_share < 0.5, "{c:?}");
    assert!(c.third_over_second > 0.0 && c.third_over_second < 0.5, "{c:?}");
}

#[test]
fn wall_light_needs_a_path_of_depth_two_and_a_bounded_depth() {
    let mut w = crate::rig::checks::corner_world(2, 8).unwrap();
    assert!(w.validate().is_ok());
    w.light_paths.path_depth = 1;
    assert!(field_of(w.validate().unwrap_err()).contains("path_depth"));
    w.light_paths.path_depth = 99;
    assert!(field_of(w.validate().unwrap_err()).contains("path_depth"));
}

#[test]
fn the_room_lights_a_plate_by_the_integrating_sphere_and_shows_past_the_rig() {
    let c = crate::rig::checks::room_check(&RigRenderOptions::default()).unwrap();
    assert!(c.pixels > 100 && c.background_pixels > 100, "{c:?}");
    assert!(c.room_rel_error < crate::rig::checks::ROOM_BOUND_REL, "{c:?}");
    assert!(c.background_rel_error < 1e-12, "{c:?}");
    // A black-draped lab: a few tenths of a per cent of the plate's light.
    assert!(c.room_share > 1e-3 && c.room_share < 1e-2, "{c:?}");
}

#[test]
fn the_room_needs_a_path_of_depth_two_and_a_lab_s_reflectance() {
    use crate::rig::world::RoomBounce;
    let mut w = small_world();
    w.light_paths.room = Some(RoomBounce { reflectance_rel: 0.05, area_m2: 72.0 });
    w.light_paths.path_depth = 2;
    assert!(w.validate().is_ok());
    w.light_paths.path_depth = 1;
    assert!(field_of(w.validate().unwrap_err()).contains("path_depth"));
    w.light_paths.path_depth = 2;
    w.light_paths.room = Some(RoomBounce { reflectance_rel: 0.99, area_m2: 72.0 });
    assert_eq!(field_of(w.validate().unwrap_err()), "light_paths.room.reflectance_rel");
    w.light_paths.room = Some(RoomBounce { reflectance_rel: 0.05, area_m2: 0.0 });
    assert_eq!(field_of(w.validate().unwrap_err()), "light_paths.room.area_m2");
}

#[test]
fn the_board_lights_the_object_from_below_and_its_cells_converge() {
    let c = crate::rig::checks::board_bounce_check(&RigRenderOptions::default()).unwrap();
    eprintln!("{c:?}");
    assert!(c.pixels > 200, "{c:?}");
    assert!(c.board_bounce_rel_error < crate::rig::checks::BOARD_BOUNCE_BOUND_REL, "{c:?}");
    // A white board under the object: a visible share of its light, not most of it.
    assert!(c.board_bounce_share > 0.01 && c.board_bounce_share < 0.5, "{c:?}");
}

#[test]
fn the_board_bounce_needs_a_board_and_a_path_of_depth_two() {
    let mut w = crate::rig::checks::board_world(true).unwrap();
    assert!(w.validate().is_ok());
    w.light_paths.path_depth = 1;
    assert!(field_of(w.validate().unwrap_err()).contains("path_depth"));
    w.light_paths.path_depth = 2;
    w.board = None;
    assert_eq!(field_of(w.validate().unwrap_err()), "light_paths.board_bounce");
}

#[test]
#[ignore]
fn pose_setup_breakdown() {
    let mut world = RigWorld::default();
    let body = world.cameras[0].body.clone();
    let fov = 2.0 * (384.0f64 / 3000.0).atan();
    world.cameras[0] = RigWorld::default_camera("cam0", 1024, 768, fov, [0.35, 0.92, -0.25]).unwrap();
    world.cameras[0].body = body;
    let rig = PreparedRig::new(world).unwrap();
    let t = std::time::Instant::now();
    let cache = rig.prepare_pose(0, &super::checks::pose(0.1, 0.4, [0.0; 3]), &RigRenderOptions::default()).unwrap();
    eprintln!("setup {:?}: {:?}", t.elapsed(), cache.stats());
}
