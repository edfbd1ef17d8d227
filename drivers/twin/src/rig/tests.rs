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
