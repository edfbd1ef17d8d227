//! Assignment: every direction to one window, the one with the larger margin; bright
//! sources kept whole.

use super::assign::{assign_directions, BrightSources};
use super::cube_map::CubeMap;
use super::lit_screen::LitScreen;
use super::occluders::Occluders;
use super::test_rigs::screen_plane_1m;
use super::window::{rasterise_window, Window, WindowScene};
use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};
use std::collections::BTreeSet;

fn scene() -> WindowScene {
    WindowScene { screen: LitScreen::from_planes(&[screen_plane_1m()]).unwrap(), occluders: Occluders::default(), reference_point_board_m: Point3::origin() }
}

/// Two windows of the same screen, the board turned 20° about z between them.
fn two_windows(map: &CubeMap) -> (Vec<Window>, [Vector3<f64>; 2]) {
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 20f64.to_radians());
    let poses = [Isometry3::identity(), Isometry3::from_parts(Default::default(), UnitQuaternion::from_rotation_matrix(&turn))];
    let windows = poses.iter().map(|p| rasterise_window(map, &scene(), p)).collect();
    // Each window's centre: the screen's centre seen from o, in B.
    let centres = poses.map(|p| p.rotation.inverse() * Vector3::y());
    (windows, centres)
}

fn disc(map: &CubeMap, centre: &Vector3<f64>, radius_deg: f64) -> Vec<f64> {
    map.sample(|d| if d.angle(centre) < radius_deg.to_radians() { 1000.0 } else { 1.0 })
}

#[test]
fn overlapping_windows_are_split_by_margin_and_their_union_is_kept() {
    let map = CubeMap::new(64).unwrap();
    let (w, _) = two_windows(&map);
    let a = assign_directions(&map, &w, None).unwrap();
    let (mut both, mut union_sr) = (0, 0.0);
    for t in 0..map.texel_count() {
        let inside: Vec<usize> = (0..2).filter(|&i| w[i].lit.contains_texel(t)).collect();
        match (inside.len(), a.owner(t)) {
            (0, owner) => assert_eq!(owner, None),
            (1, owner) => assert_eq!(owner, Some(inside[0])),
            (_, Some(o)) => {
                both += 1;
                assert!(w[o].margin_rad(t) >= w[1 - o].margin_rad(t), "texel {t}");
            }
            (_, None) => panic!("texel {t} in two windows but unassigned"),
        }
        if !inside.is_empty() {
            union_sr += map.solid_angle_sr(t);
        }
    }
    assert!(both > 100, "the windows should overlap ({both} texels)");
    assert!((a.union_sr(&map) - union_sr).abs() < 1e-12);
    let (d0, d1) = (a.directions_for(0), a.directions_for(1));
    assert!(d0.texels().all(|t| !d1.contains_texel(t)));
    assert!((d0.solid_angle_sr(&map) + d1.solid_angle_sr(&map) - union_sr).abs() < 1e-12);
}

#[test]
fn a_bright_source_on_the_margin_divide_goes_whole_to_one_window() {
    let map = CubeMap::new(64).unwrap();
    let (w, c) = two_windows(&map);
    // Midway between the window centres the margins are equal by symmetry: the plain
    // rule cuts a source there in two.
    let middle = (c[0] + c[1]).normalize();
    let radiance = disc(&map, &middle, 4.0);
    let sun: Vec<usize> = (0..map.texel_count()).filter(|&t| radiance[t] > 10.0).collect();
    let plain = assign_directions(&map, &w, None).unwrap();
    let owners: BTreeSet<_> = sun.iter().map(|&t| plain.owner(t)).collect();
    assert_eq!(owners.len(), 2, "the plain rule should split it: {owners:?}");

    let bright = BrightSources::new(&map, radiance, 10.0).unwrap();
    let a = assign_directions(&map, &w, Some(&bright)).unwrap();
    let owners: BTreeSet<_> = sun.iter().map(|&t| a.owner(t)).collect();
    assert_eq!(owners.len(), 1, "{owners:?}");
    assert_eq!(a.bright_sources.len(), 1);
    let report = &a.bright_sources[0];
    assert_eq!(report.texels, sun);
    assert_eq!(report.kept_power_fraction, 1.0);
    assert_eq!(Some(report.window), owners.into_iter().next());
}

#[test]
fn a_source_hanging_over_the_outer_edge_keeps_only_its_inside_part() {
    let map = CubeMap::new(64).unwrap();
    let (w, _) = two_windows(&map);
    // Window 0's left edge (azimuth −31°): window 1, turned 20° toward +x, starts at −11°.
    let edge = Vector3::new(-0.61, 1.0, 0.0).normalize();
    assert!(w[0].lit.contains(&map, &(edge + Vector3::new(0.02, 0.0, 0.0))));
    assert!(!w[1].lit.contains(&map, &edge), "window 1 must not reach the left edge");
    let bright = BrightSources::new(&map, disc(&map, &edge, 3.0), 10.0).unwrap();
    let a = assign_directions(&map, &w, Some(&bright)).unwrap();
    let report = &a.bright_sources[0];
    assert_eq!(report.window, Some(0));
    assert!(report.kept_power_fraction > 0.3 && report.kept_power_fraction < 0.7, "{report:?}");
    for &t in &report.texels {
        assert_eq!(a.owner(t), if w[0].lit.contains_texel(t) { Some(0) } else { None });
    }
}

#[test]
fn sources_are_connected_across_cube_edges_and_bad_radiance_is_refused() {
    let map = CubeMap::new(32).unwrap();
    let corner = Vector3::new(1.0, 1.0, 1.0).normalize();
    let far = -corner;
    let radiance = map.sample(|d| if d.angle(&corner) < 0.2 || d.angle(&far) < 0.1 { 5.0 } else { 0.0 });
    let b = BrightSources::new(&map, radiance, 1.0).unwrap();
    let components = b.components(&map);
    assert_eq!(components.len(), 2, "the disc on the cube's corner spans three faces and is one source");
    let faces = |c: &Vec<usize>| c.iter().map(|t| t / (32 * 32)).collect::<BTreeSet<_>>().len();
    assert!(components.iter().all(|c| faces(c) == 3));
    let mut bad = vec![0.0; map.texel_count()];
    bad[7] = f64::NAN;
    assert!(BrightSources::new(&map, bad, 1.0).unwrap_err().to_string().starts_with("radiance[7]"));
    assert!(BrightSources::new(&map, vec![0.0; 3], 1.0).is_err());
}
