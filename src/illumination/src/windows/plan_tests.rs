//! Plans: the poses give the views, the masks light the assigned directions, and each
//! refusal comes with its reason.

use super::assign::BrightSources;
use super::cube_map::CubeMap;
use super::occluders::OrientedBox;
use super::plan::{plan_views, PlanOptions, Refusal};
use super::plan_rig::{projected_screen, PlanRig};
use super::pose_for_view::{Limit, PanTiltLimits, PoseError};
use super::screen_points::ScreenPoints;
use super::test_rigs::{camera_looking_at_origin, four_camera_rig, twin_rig, view, PIXEL_M};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vilcap_scene::world::{rotation_from_forward_up, Beam, Intrinsics};

fn reasons(plan: &super::plan::ViewPlan) -> Vec<(usize, Refusal)> {
    plan.refused.iter().map(|r| (r.camera, r.reason.clone())).collect()
}

/// Σ over lit pixels of each pixel's solid angle seen from `o_t` (finite differences of
/// `s(p)`), an estimate of the lit solid angle independent of the cube map.
fn mask_solid_angle_sr(screen: &dyn ScreenPoints, mask: &super::mask::ProjectorMask, o_t: &Point3<f64>) -> f64 {
    let (w, h) = screen.size_px();
    let mut sum = 0.0;
    for y in 0..h.saturating_sub(1) {
        for x in 0..w.saturating_sub(1) {
            if !mask.is_lit(x, y) {
                continue;
            }
            let (Some(s), Some(sx), Some(sy)) = (screen.screen_point_m(x, y), screen.screen_point_m(x + 1, y), screen.screen_point_m(x, y + 1)) else { continue };
            let area = (sx - s).cross(&(sy - s));
            let r = s - o_t;
            sum += area.dot(&r).abs() / r.norm().powi(3);
        }
    }
    sum
}

#[test]
fn the_four_camera_rig_plans_a_view_whose_poses_and_masks_check_out() {
    let map = CubeMap::new(128).unwrap();
    let rig = four_camera_rig();
    let screen = super::test_rigs::screen_points_1m();
    let v = view(-50.0, 45.0);
    let plan = &plan_views(&rig, &map, &[v], &screen, None, &PlanOptions::default()).unwrap()[0];
    assert!(plan.can_be_had());
    for shot in &plan.shots {
        // The pose makes this camera see o from the view, by the kinematics directly.
        let t = rig.kinematics.world_from_board(shot.pose.pan_rad, shot.pose.tilt_rad);
        let seen = t.rotation.inverse() * (rig.cameras[shot.camera].position_m() - t * Point3::origin()).normalize();
        assert!((seen - v).norm() < 1e-9, "{}: {seen:?}", shot.camera_name);
        // The mask lights what was assigned: pixel solid angles sum to the set's.
        let lit = mask_solid_angle_sr(&screen, &shot.mask, &(t * Point3::origin()));
        assert!(((lit - shot.directions_sr) / shot.directions_sr).abs() < 0.02, "{}: {lit} vs {}", shot.camera_name, shot.directions_sr);
        assert!(shot.mask.lit_count() > 0);
    }
}

#[test]
fn views_that_cannot_be_had_say_why() {
    let map = CubeMap::new(32).unwrap();
    let screen = super::test_rigs::screen_points_1m();
    let options = PlanOptions::default();
    let mut rig = four_camera_rig();

    // Grazing: the tags face 80° away from every camera.
    let grazing = &plan_views(&rig, &map, &[view(90.0, 10.0)], &screen, None, &options).unwrap()[0];
    assert!(!grazing.can_be_had());
    assert!(reasons(grazing).iter().all(|(_, r)| matches!(r, Refusal::TagsTooOblique { .. })), "{:?}", reasons(grazing));

    // A long lens: the board does not fit the image.
    rig.cameras[0] = camera_looking_at_origin("tele", [0.0, 0.85, 0.52], 20000.0);
    let p = &plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, None, &options).unwrap()[0];
    assert!(matches!(reasons(p)[0], (0, Refusal::BoardOutOfView { .. })), "{:?}", reasons(p));

    // Tight limits: the tilt the view needs is not allowed.
    let mut rig = four_camera_rig();
    rig.limits = PanTiltLimits { tilt_min_rad: -0.2, tilt_max_rad: 0.2, ..rig.limits };
    let p = &plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, None, &options).unwrap()[0];
    assert!(!p.can_be_had());
    for (_, r) in reasons(p) {
        assert!(matches!(r, Refusal::Pose(PoseError::OutOfLimits(v)) if matches!(v.limit, Limit::TiltMin | Limit::TiltMax)), "{r:?}");
    }

    // Two cameras at the same place: the second has nothing left to light.
    let mut rig = four_camera_rig();
    rig.cameras[1] = camera_looking_at_origin("twin-of-front", [0.0, 0.85, 0.52], 800.0);
    let p = &plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, None, &options).unwrap()[0];
    assert!(reasons(p).contains(&(1, Refusal::NothingToLight)), "{:?}", reasons(p));

    // A wall between the object and the screen: no window at all.
    let mut rig = four_camera_rig();
    rig.scene.occluders.rig.push(OrientedBox::axis_aligned([-3.0, 0.5, -3.0], [3.0, 0.6, 3.0]));
    let p = &plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, None, &options).unwrap()[0];
    assert!(reasons(p).iter().all(|(_, r)| *r == Refusal::EmptyWindow), "{:?}", reasons(p));

    // Bad input is an error, not a refusal.
    let e = plan_views(&four_camera_rig(), &map, &[Vector3::zeros()], &screen, None, &options).unwrap_err();
    assert!(e.to_string().starts_with("views_board[0]"), "{e}");
}

#[test]
fn the_projector_beam_refuses_a_lens_in_view_and_an_object_in_the_beam() {
    let map = CubeMap::new(32).unwrap();
    let screen = super::test_rigs::screen_points_1m();
    let mut rig: PlanRig = four_camera_rig();
    // A projector behind the object throwing straight through it onto the screen.
    let r = rotation_from_forward_up([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let pose = Isometry3::from_parts(Translation3::new(0.0, -1.0, 0.0), UnitQuaternion::from_rotation_matrix(&r));
    let k = Intrinsics { fx_px: 1600.0, fy_px: 1600.0, cx_px: 512.0, cy_px: 384.0 };
    rig.beam = Some(Beam::new(pose, &k, 1024, 768, &[super::test_rigs::screen_plane_1m()]));
    let p = &plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, None, &PlanOptions::default()).unwrap()[0];
    let r = reasons(p);
    assert!(matches!(r[0], (0, Refusal::ProjectorLensInView { .. })), "front camera looks past the object into the lens: {r:?}");
    assert!(r.iter().any(|(c, x)| *c == 2 && matches!(x, Refusal::ObjectInBeam { .. })), "{r:?}");
}

#[test]
fn a_bright_source_is_reported_with_the_camera_that_lights_it() {
    let map = CubeMap::new(64).unwrap();
    let rig = four_camera_rig();
    let screen = super::test_rigs::screen_points_1m();
    let plan = &plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, None, &PlanOptions::default()).unwrap()[0];
    // Put a sun in the middle of the front camera's assigned directions.
    let front = plan.shots.iter().find(|s| s.camera_name == "front").unwrap();
    let inside = front.directions.texels().max_by(|&a, &b| {
        let margin = |t: usize| front.directions.texels().map(|u| map.direction(t).angle(&map.direction(u))).fold(0.0, f64::max);
        margin(b).total_cmp(&margin(a))
    });
    let sun = map.direction(inside.unwrap());
    let bright = BrightSources::from_fn(&map, |d| if d.angle(&sun) < 0.05 { 1e4 } else { 1.0 }, 100.0).unwrap();
    let plan = &plan_views(&rig, &map, &[view(30.0, 60.0)], &screen, Some(&bright), &PlanOptions::default()).unwrap()[0];
    assert_eq!(plan.bright_sources.len(), 1);
    assert_eq!(plan.bright_sources[0].window, Some(front.camera));
    assert_eq!(plan.bright_sources[0].kept_power_fraction, 1.0);
}

#[test]
fn the_twin_rig_plans_only_low_views_and_its_tags_are_too_oblique_by_default() {
    let (rig_file, world) = twin_rig();
    let rig = PlanRig::from_world(&rig_file, &world).unwrap();
    let screen = projected_screen(&rig_file, &world).unwrap();
    let map = CubeMap::new(64).unwrap();
    let views = [view(90.0, 5.0), view(90.0, 12.0), view(90.0, 45.0), view(0.0, 5.0)];
    // Its camera sits 29° below the object; tilt reaches 45°: the tags are never closer
    // than ~74° to facing it, past the default 60°.
    let strict = plan_views(&rig, &map, &views, &screen, None, &PlanOptions::default()).unwrap();
    for p in &strict[..3] {
        assert!(!p.can_be_had());
        assert!(matches!(p.refused[0].reason, Refusal::TagsTooOblique { .. } | Refusal::Pose(PoseError::OutOfLimits(_))), "{:?}", p.refused);
    }
    // From the side, low: the tilt axis would have to be turned out of the pan's plane.
    assert!(matches!(strict[3].refused[0].reason, Refusal::Pose(PoseError::Unreachable { .. })), "{:?}", strict[3].refused);
    let lenient = PlanOptions { max_tag_angle_rad: 85f64.to_radians(), ..PlanOptions::default() };
    let plans = plan_views(&rig, &map, &views, &screen, None, &lenient).unwrap();
    assert!(plans[0].can_be_had(), "{:?}", plans[0].refused);
    assert!(matches!(plans[2].refused[0].reason, Refusal::Pose(PoseError::OutOfLimits(_))), "{:?}", plans[2].refused);
    let shot = &plans[0].shots[0];
    let t = rig.kinematics.world_from_board(shot.pose.pan_rad, shot.pose.tilt_rad);
    let o_t = t * rig.scene.reference_point_board_m;
    let seen = t.rotation.inverse() * (rig.cameras[0].position_m() - o_t).normalize();
    assert!((seen - views[0]).norm() < 1e-9);
    // The beam covers less than the screen, so the window is smaller than 0.87 sr.
    assert!(shot.window_sr > 0.3 && shot.window_sr < 0.87, "{}", shot.window_sr);
    let lit = mask_solid_angle_sr(&screen, &shot.mask, &o_t);
    assert!(((lit - shot.directions_sr) / shot.directions_sr).abs() < 0.02, "{lit} vs {}", shot.directions_sr);
}

#[test]
fn a_calibrated_screen_gives_the_same_window_and_mask_as_the_known_one() {
    use super::lit_screen::LitScreen;
    use super::mask::projector_mask;
    use super::window::rasterise_window;
    use vilcap_scene::calibration::{Pose, ScreenGeometry, ScreenPlane as CalibratedPlane, SCREEN_FORMAT_VERSION};
    // The test screen's 5 mm pixel grid as a calibration: plane x = W x, plane y = W z
    // (rows run down), normal −y; a homography from pixel centres (integers) to metres.
    let h = 0.5f64.sqrt();
    let geometry = ScreenGeometry {
        format_version: SCREEN_FORMAT_VERSION,
        projector_width_px: 244,
        projector_height_px: 182,
        planes: vec![CalibratedPlane {
            world_from_plane: Pose { rotation_wxyz: [h, h, 0.0, 0.0], translation_m: [0.0, 1.0, 0.0] },
            plane_m_from_projector_px: Some([[PIXEL_M, 0.0, -0.61 + PIXEL_M / 2.0], [0.0, -PIXEL_M, 0.455 - PIXEL_M / 2.0], [0.0, 0.0, 1.0]]),
        }],
        fold: None,
        dense_map: None,
    };
    let known = super::test_rigs::screen_points_1m();
    for (x, y) in [(0, 0), (243, 0), (100, 181), (17, 99)] {
        let (a, b) = (ScreenPoints::screen_point_m(&geometry, x, y).unwrap(), known.screen_point_m(x, y).unwrap());
        assert!((a - b).norm() < 1e-12, "pixel ({x}, {y}): {a:?} vs {b:?}");
    }
    let map = CubeMap::new(64).unwrap();
    let mut rig = four_camera_rig();
    let pose = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5));
    let from_planes = rasterise_window(&map, &rig.scene, &pose);
    rig.scene.screen = LitScreen::from_geometry(&geometry).unwrap();
    let from_geometry = rasterise_window(&map, &rig.scene, &pose);
    assert_eq!(from_planes.lit, from_geometry.lit);
    let o = Point3::origin();
    assert_eq!(projector_mask(&map, &from_planes.lit, &geometry, &pose, &o), projector_mask(&map, &from_planes.lit, &known, &pose, &o));
}

/// One camera position takes the whole window: its mask must light every projector pixel
/// the object's reference point sees lit screen through, to the window's outline, not
/// only those whose cube-map texel has its centre on the screen (which leaves a dark
/// band a texel wide along the outline).
#[test]
fn one_window_s_mask_lights_its_whole_window_to_the_outline() {
    use super::mask::projector_mask;
    use super::window::lit_point_along;
    let (rig_file, world) = twin_rig();
    let rig = PlanRig::from_world(&rig_file, &world).unwrap();
    let screen = projected_screen(&rig_file, &world).unwrap();
    let map = CubeMap::new(32).unwrap();
    let lenient = PlanOptions { max_tag_angle_rad: 85f64.to_radians(), ..PlanOptions::default() };
    let plan = &plan_views(&rig, &map, &[view(90.0, 5.0)], &screen, None, &lenient).unwrap()[0];
    let shot = &plan.shots[0];
    let t = shot.pose.world_from_board;
    let o_t = t * rig.scene.reference_point_board_m;
    let boxes = rig.scene.occluders.in_rig_frame(&t);
    let centres_only = projector_mask(&map, &shot.directions, &screen, &t, &rig.scene.reference_point_board_m);
    let (w, h) = screen.size_px();
    let (mut seen, mut lit, mut lit_by_centres, mut lit_outside) = (0usize, 0usize, 0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let Some(s) = screen.screen_point_m(x, y) else { continue };
            let d = (s - o_t).normalize();
            let in_window = lit_point_along(&rig.scene.screen, &boxes, &o_t, &d).is_some_and(|p| (p - s).norm() < 1e-6);
            match (in_window, shot.mask.is_lit(x, y)) {
                (true, true) => lit += 1,
                (false, true) => lit_outside += 1,
                _ => {}
            }
            seen += usize::from(in_window);
            lit_by_centres += usize::from(in_window && centres_only.is_lit(x, y));
        }
    }
    assert!(seen > 10_000, "{seen}");
    assert!(lit as f64 >= 0.998 * seen as f64, "the mask lights {lit} of the window's {seen} pixels");
    assert!((lit_by_centres as f64) < 0.99 * seen as f64, "texel centres alone light {lit_by_centres} of {seen}: the outline band this test is about is not there");
    // What it lights past the window: outline texels' pixels behind a body, a sliver.
    assert!((lit_outside as f64) < 0.01 * seen as f64, "{lit_outside} lit pixels outside the window");
}
