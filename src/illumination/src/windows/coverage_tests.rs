//! Coverage: exact at a displaced point for one window; four windows disjoint at the
//! object's centre and at most 4 × 0.87 sr together; parallax strips where the two
//! windows' screen points lie at different distances, none where they do not.

use super::assign::assign_directions;
use super::coverage::{point_coverage, LitShot, SurfacePoint};
use super::cube_map::CubeMap;
use super::plan::{plan_views, PlanOptions};
use super::solid_angle::{centred_rectangle_solid_angle_sr, polygon_form_factor, polygon_solid_angle_sr};
use super::test_rigs::{four_camera_rig, screen_points_1m, view};
use super::lit_screen::LitScreen;
use super::occluders::Occluders;
use super::test_rigs::screen_plane_1m;
use super::window::{rasterise_window, WindowScene};
use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

#[test]
fn one_window_seen_from_a_displaced_point_has_the_exact_solid_angle_and_form_factor() {
    let map = CubeMap::new(128).unwrap();
    let mut scene = four_camera_rig().scene;
    scene.occluders = Default::default();
    let pose = Isometry3::identity();
    let window = rasterise_window(&map, &scene, &pose);
    let assigned = assign_directions(&map, &[window], None).unwrap().directions_for(0);
    let x = SurfacePoint { position_board_m: Point3::new(0.03, -0.02, 0.04), normal_board: Vector3::new(0.2, 1.0, 0.1) };
    let c = point_coverage(&map, &scene, &[LitShot { world_from_board: pose, directions: &assigned }], &x).unwrap();
    let corners = scene.screen.polygons()[0].vertices_m();
    let exact_sr = polygon_solid_angle_sr(&x.position_board_m, corners);
    assert!(((c.lit_sr - exact_sr) / exact_sr).abs() < 0.01, "{} vs {exact_sr}", c.lit_sr);
    let exact_share = polygon_form_factor(&x.position_board_m, &x.normal_board, corners);
    assert!(((c.cosine_weighted_lit_fraction - exact_share) / exact_share).abs() < 0.01, "{} vs {exact_share}", c.cosine_weighted_lit_fraction);
    assert!((c.hemisphere_sr - 2.0 * PI).abs() < 0.01 * 2.0 * PI);
    assert!((c.lit_sr + c.hole_sr - c.hemisphere_sr).abs() < 1e-9);
    assert_eq!(c.overlap_sr, 0.0);
}

#[test]
fn four_windows_never_light_a_direction_twice_at_the_centre_and_cover_at_most_3_48_sr() {
    let map = CubeMap::new(128).unwrap();
    let rig = four_camera_rig();
    let screen = screen_points_1m();
    let plans = plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, None, &PlanOptions::default()).unwrap();
    let plan = &plans[0];
    assert_eq!(plan.shots.len(), 4, "refused: {:?}", plan.refused);
    let at_o = SurfacePoint { position_board_m: Point3::origin(), normal_board: Vector3::z() };
    let whole_sphere = point_coverage(&map, &rig.scene, &plan.lit_shots(), &at_o).unwrap();
    assert!(whole_sphere.counts.iter().all(|&n| n <= 1), "a direction lit twice at o");
    assert_eq!(whole_sphere.overlap_sr, 0.0);
    assert_eq!(whole_sphere.unlit_strip_sr, 0.0);

    let union_sr: f64 = plan.shots.iter().map(|s| s.directions_sr).sum();
    let lit_at_o_sr: f64 = (0..map.texel_count()).filter(|&t| whole_sphere.counts[t] == 1).map(|t| map.solid_angle_sr(t)).sum();
    assert!((union_sr - lit_at_o_sr).abs() < 1e-9, "assigned {union_sr} vs traced {lit_at_o_sr}");
    let single = centred_rectangle_solid_angle_sr(1.22, 0.91, 1.0);
    assert!(union_sr <= 3.48, "{union_sr}");
    assert!(plan.shots.iter().all(|s| s.window_sr <= single * 1.005), "{:?}", plan.shots.iter().map(|s| s.window_sr).collect::<Vec<_>>());
    let largest = plan.shots.iter().map(|s| s.window_sr).fold(0.0, f64::max);
    assert!(union_sr >= largest && union_sr <= plan.shots.iter().map(|s| s.window_sr).sum::<f64>() + 1e-12);

    // The masks agree: no texel is reached from o through the lit pixels of two masks.
    let mut claimed = vec![usize::MAX; map.texel_count()];
    for (k, shot) in plan.shots.iter().enumerate() {
        let t = &shot.pose.world_from_board;
        for y in 0..182 {
            for x in 0..244 {
                if !shot.mask.is_lit(x, y) {
                    continue;
                }
                let s = (screen.point)(x, y).unwrap();
                let texel = map.texel_of(&(t.rotation.inverse() * (s - t * Point3::origin()))).unwrap();
                assert!(claimed[texel] == usize::MAX || claimed[texel] == k, "texel {texel} lit by shots {} and {k}", claimed[texel]);
                claimed[texel] = k;
            }
        }
    }
}

/// Two windows of the screen (its centre moved `shift_m` along x), the board turned ±25°
/// about z between them; each direction assigned by margin. Surface points 20 cm from o
/// along ±x, facing the screen.
fn seam_coverage(shift_m: f64, rho_m: f64) -> [super::coverage::PointCoverage; 2] {
    let map = CubeMap::new(128).unwrap();
    let mut plane = screen_plane_1m();
    plane.centre_m[0] = shift_m;
    let scene = WindowScene { screen: LitScreen::from_planes(&[plane]).unwrap(), occluders: Occluders::default(), reference_point_board_m: Point3::origin() };
    let turn = |deg: f64| Isometry3::from_parts(Default::default(), UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&Vector3::z_axis(), deg.to_radians())));
    let poses = [turn(-25.0), turn(25.0)];
    let windows: Vec<_> = poses.iter().map(|p| rasterise_window(&map, &scene, p)).collect();
    let a = assign_directions(&map, &windows, None).unwrap();
    let sets = [a.directions_for(0), a.directions_for(1)];
    assert!(!sets[0].is_empty() && !sets[1].is_empty());
    let shots = [0, 1].map(|i| LitShot { world_from_board: poses[i], directions: &sets[i] });
    [1.0, -1.0].map(|side| {
        let x = SurfacePoint { position_board_m: Point3::new(side * rho_m, 0.0, 0.0), normal_board: Vector3::y() };
        point_coverage(&map, &scene, &shots, &x).unwrap()
    })
}

#[test]
fn windows_whose_seam_is_equally_far_move_together_and_leave_no_strip() {
    // Symmetric: at the seam both screen points are at the same distance, and in the
    // board frame a window's content moves by (I − ωωᵀ)(x − o)/D whatever its pose.
    let [right, left] = seam_coverage(0.0, 0.2);
    for c in [&right, &left] {
        assert_eq!((c.overlap_sr, c.unlit_strip_sr), (0.0, 0.0));
    }
    // ... although the outline moved by about ρ/D = 0.2 rad: many directions changed.
    let changed = right.counts.iter().zip(&left.counts).filter(|(a, b)| a != b).count();
    assert!(changed > 500, "{changed} texels changed");
}

#[test]
fn an_off_centre_screen_opens_a_doubly_lit_strip_on_one_side_and_a_gap_on_the_other() {
    let near = seam_coverage(0.3, 0.1);
    let far = seam_coverage(0.3, 0.2);
    for [right, left] in [&near, &far] {
        assert!(right.overlap_sr > 0.005 && right.unlit_strip_sr == 0.0, "{} {}", right.overlap_sr, right.unlit_strip_sr);
        assert!(left.unlit_strip_sr > 0.005 && left.overlap_sr == 0.0, "{} {}", left.overlap_sr, left.unlit_strip_sr);
    }
    assert!(far[0].overlap_sr > near[0].overlap_sr && far[1].unlit_strip_sr > near[1].unlit_strip_sr);
    let texel_sr = 4.0 * PI / (6.0 * 128.0 * 128.0);
    assert!(far[0].overlap_sr < 400.0 * texel_sr, "a strip, not a window: {}", far[0].overlap_sr);
}
