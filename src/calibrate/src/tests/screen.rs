//! `calibrate_planar_screen`: a projector throwing onto a known flat or corner screen, a
//! camera seeing the projected tag corners, the board and a sheet per plane — exact
//! (the answer to rounding), with 0.1 px corner noise (within the 1 mm), with an
//! outlier; refusals of degenerate input.

use crate::{calibrate_planar_screen, CalibrateError, PlanarScreenFit, PlanarScreenInput, ProjectedPoint, MIN_SCREEN_POINTS_PER_PLANE};
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use vilcap_apriltag::twin_board::pose_camera_intrinsics;
use vilcap_twin::hash::{splitmix64, unit_from_hash};

const PROJECTOR_W: u32 = 1024;
const PROJECTOR_H: u32 = 768;
const PROJECTOR_F_PX: f64 = 1638.4;

/// OpenCV axes (x right, y down, z forward) at `position`, looking at `target`, W's z up.
fn look_at(position: [f64; 3], target: [f64; 3]) -> Isometry3<f64> {
    let (p, t) = (Vector3::from(position), Vector3::from(target));
    let forward = (t - p).normalize();
    let right = forward.cross(&Vector3::z()).normalize();
    let down = forward.cross(&right);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, forward]));
    Isometry3::from_parts(Translation3::from(p), UnitQuaternion::from_rotation_matrix(&r))
}

/// A panel frame: x in the surface, y up (W's z), z its normal `normal`.
fn panel(centre: [f64; 3], normal: [f64; 3]) -> Isometry3<f64> {
    let z = Vector3::from(normal).normalize();
    let y = Vector3::z();
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(Translation3::from(Vector3::from(centre)), UnitQuaternion::from_rotation_matrix(&r))
}

struct Rig {
    world_from_projector: Isometry3<f64>,
    world_from_camera: Isometry3<f64>,
    panels: Vec<Isometry3<f64>>,
    world_from_board: Isometry3<f64>,
}

impl Rig {
    fn flat() -> Rig {
        Rig {
            world_from_projector: look_at([0.0, -0.3, 0.96], [0.0, 1.0, 0.06]),
            world_from_camera: look_at([0.35, -0.7, 0.35], [0.0, 1.0, 0.06]),
            panels: vec![panel([0.0, 1.0, 0.06], [0.0, -1.0, 0.0])],
            world_from_board: Isometry3::from_parts(Translation3::new(-0.09, 0.06, 0.0), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)),
        }
    }

    /// A right-angle corner whose fold is at (0.05, 1.25, ·), left wall then right.
    fn corner() -> Rig {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let fold = [0.05, 1.25, 0.0];
        let walls = [-1.0, 1.0].map(|side: f64| panel([fold[0] + side * s * 0.4, fold[1] - s * 0.4, 0.06], [-side * s, -s, 0.0]));
        Rig { panels: walls.to_vec(), ..Rig::flat() }
    }

    /// Projector pixel `p`'s ray: the nearest panel it meets, and the point in W.
    fn screen_point(&self, p: [f64; 2]) -> Option<(usize, Point3<f64>)> {
        let d = self.world_from_projector.rotation * Vector3::new((p[0] - 511.5) / PROJECTOR_F_PX, (p[1] - 383.5) / PROJECTOR_F_PX, 1.0);
        let o = self.world_from_projector.translation.vector;
        self.panels
            .iter()
            .enumerate()
            .filter_map(|(k, pl)| {
                let n = pl.rotation * Vector3::z();
                let s = n.dot(&(pl.translation.vector - o)) / n.dot(&d);
                (s > 0.0 && s.is_finite()).then_some((k, s))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, s)| (k, Point3::from(o + d * s)))
    }

    /// The projected tag corners the camera sees: a grid of 40 px squares every 64 px,
    /// each square one group; `noise_px` of Gaussian noise on every image point.
    fn points(&self, noise_px: f64, seed: u64) -> Vec<ProjectedPoint> {
        let k = pose_camera_intrinsics();
        let camera_from_world = self.world_from_camera.inverse();
        let mut out = Vec::new();
        let mut group = 0u32;
        for ty in 0..11 {
            for tx in 0..15 {
                let (x0, y0) = (40.0 + 64.0 * tx as f64, 40.0 + 64.0 * ty as f64);
                for (c, p) in [[x0, y0], [x0 + 40.0, y0], [x0 + 40.0, y0 + 40.0], [x0, y0 + 40.0]].into_iter().enumerate() {
                    let Some((_, w)) = self.screen_point(p) else { continue };
                    let Some(q) = k.project(&(camera_from_world * w)) else { continue };
                    let i = u64::from(group) * 4 + c as u64;
                    let image_px = [q.x + noise_px * gauss(seed, 2 * i), q.y + noise_px * gauss(seed, 2 * i + 1)];
                    if image_px[0] > 0.0 && image_px[0] < 1023.0 && image_px[1] > 0.0 && image_px[1] < 767.0 {
                        out.push(ProjectedPoint { group, image_px, projector_px: p });
                    }
                }
                group += 1;
            }
        }
        out
    }

    fn input(&self, points: Vec<ProjectedPoint>) -> PlanarScreenInput {
        let camera_from_world = self.world_from_camera.inverse();
        // The first sheet's z faces away from the camera, the others' toward it: both signs.
        let flip = Isometry3::rotation(Vector3::y() * std::f64::consts::PI);
        let sheets = self.panels.iter().enumerate().map(|(k, p)| camera_from_world * p * if k == 0 { flip } else { Isometry3::identity() }).collect();
        PlanarScreenInput {
            intrinsics: pose_camera_intrinsics(),
            world_from_board: self.world_from_board,
            camera_from_board: camera_from_world * self.world_from_board,
            camera_from_sheets: sheets,
            points,
            projector_width_px: PROJECTOR_W,
            projector_height_px: PROJECTOR_H,
        }
    }

    /// Largest distance, metres, between the fit's `s(p)` and the truth over an 8 px grid
    /// of the projector pixels at least `fold_margin_px` from a fold.
    fn max_error_m(&self, fit: &PlanarScreenFit, fold_margin_px: f64) -> f64 {
        let mut worst = 0.0f64;
        for y in (0..PROJECTOR_H).step_by(8) {
            for x in (0..PROJECTOR_W).step_by(8) {
                let p = [x as f64, y as f64];
                let Some((plane, truth)) = self.screen_point(p) else { continue };
                if self.panels.len() == 2 {
                    let near = [-fold_margin_px, fold_margin_px].iter().any(|d| self.screen_point([p[0] + d, p[1]]).map(|h| h.0) != Some(plane));
                    if near {
                        continue;
                    }
                }
                let est = fit.geometry.screen_point_m(Point2::new(p[0], p[1])).expect("every pixel has a point");
                worst = worst.max((est - truth).norm());
            }
        }
        worst
    }
}

fn gauss(seed: u64, k: u64) -> f64 {
    let draw = |c: u64| unit_from_hash(splitmix64(seed ^ splitmix64(2 * k + c)));
    (-2.0 * draw(0).max(1e-300).ln()).sqrt() * (std::f64::consts::TAU * draw(1)).cos()
}

#[test]
fn exact_measurements_give_the_flat_screen_to_rounding() {
    let rig = Rig::flat();
    let points = rig.points(0.0, 1);
    assert!(points.len() > 400, "{} points", points.len());
    let fit = calibrate_planar_screen(&rig.input(points)).unwrap();
    assert_eq!(fit.geometry.planes.len(), 1);
    assert!(fit.geometry.fold.is_none());
    assert_eq!(fit.groups_dropped, 0);
    let err = rig.max_error_m(&fit, 0.0);
    assert!(err < 1e-7, "{err} m");
    assert!(fit.planes[0].rms_m < 1e-8, "{:?}", fit.planes[0]);
    // The plane's z faces the object (the camera's side), whichever way the sheet's did.
    let n = fit.geometry.planes[0].world_from_plane.to_isometry().rotation * Vector3::z();
    assert!((n - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-9, "{n:?}");
    assert!((fit.world_from_camera.translation.vector - rig.world_from_camera.translation.vector).norm() < 1e-12);
}

#[test]
fn a_tenth_of_a_pixel_of_corner_noise_stays_within_a_millimetre() {
    let rig = Rig::flat();
    let fit = calibrate_planar_screen(&rig.input(rig.points(0.1, 7))).unwrap();
    let err = rig.max_error_m(&fit, 0.0);
    // 0.1 px at ≈ 1.9 m and f = 1100 px is ≈ 0.2 mm per point, averaged over hundreds.
    assert!(err < 1e-3, "{err} m");
    assert!(err > 1e-6, "the noise must show: {err} m");
    let r = &fit.planes[0];
    assert!(r.rms_m > 5e-5 && r.rms_m < 5e-4, "{r:?}");
    assert_eq!(r.outliers_dropped, 0, "Gaussian noise has no outliers at 6× the median");
}

#[test]
fn an_outlying_point_is_dropped_and_does_not_bend_the_fit() {
    let rig = Rig::flat();
    let mut points = rig.points(0.0, 1);
    points[37].image_px[0] += 15.0;
    let fit = calibrate_planar_screen(&rig.input(points)).unwrap();
    assert_eq!(fit.planes[0].outliers_dropped, 1);
    let err = rig.max_error_m(&fit, 0.0);
    assert!(err < 1e-7, "{err} m");
}

#[test]
fn a_corner_screen_gets_one_homography_per_wall_and_the_fold() {
    let rig = Rig::corner();
    let points = rig.points(0.0, 1);
    let fit = calibrate_planar_screen(&rig.input(points)).unwrap();
    assert_eq!(fit.geometry.planes.len(), 2);
    assert!(fit.groups_dropped >= 5, "the tags across the fold are dropped: {}", fit.groups_dropped);
    assert_eq!(fit.fold_misassigned, 0);
    for r in &fit.planes {
        assert!(r.points_used >= 100 && r.rms_m < 1e-8, "{r:?}");
    }
    // The fold: the true fold line's pixels are on the fitted line, to rounding.
    let fold = fit.geometry.fold.as_ref().unwrap().line_abc_projector_px;
    let norm = fold[0].hypot(fold[1]);
    let mut on_fold = 0;
    for y in (0..PROJECTOR_H).step_by(16) {
        // The pixel in this row where the wall changes, by bisection.
        let y = y as f64;
        let (mut a, mut b) = (0.0, PROJECTOR_W as f64 - 1.0);
        if rig.screen_point([a, y]).map(|h| h.0) == rig.screen_point([b, y]).map(|h| h.0) {
            continue;
        }
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if rig.screen_point([m, y]).map(|h| h.0) == Some(0) {
                a = m
            } else {
                b = m
            }
        }
        let d = (fold[0] * a + fold[1] * y + fold[2]) / norm;
        assert!(d.abs() < 1e-4, "row {y}: {d} px off the fold");
        on_fold += 1;
    }
    assert!(on_fold > 40);
    // Wall 0 (the left) is the fold's non-positive side, as ScreenGeometry has it.
    assert_eq!(fit.geometry.plane_of(Point2::new(100.0, 400.0)), 0);
    assert_eq!(fit.geometry.plane_of(Point2::new(900.0, 400.0)), 1);
    let err = rig.max_error_m(&fit, 0.0);
    assert!(err < 1e-7, "{err} m");
}

#[test]
fn a_noisy_corner_screen_stays_within_a_millimetre() {
    let rig = Rig::corner();
    let fit = calibrate_planar_screen(&rig.input(rig.points(0.1, 3))).unwrap();
    let err = rig.max_error_m(&fit, 0.0);
    assert!(err < 1e-3 && err > 1e-6, "{err} m");
}

fn refusal(input: &PlanarScreenInput) -> CalibrateError {
    calibrate_planar_screen(input).expect_err("must be refused")
}

#[test]
fn too_few_points_are_refused_with_the_count() {
    let rig = Rig::flat();
    let points: Vec<_> = rig.points(0.0, 1).into_iter().take(MIN_SCREEN_POINTS_PER_PLANE - 1).collect();
    match refusal(&rig.input(points)) {
        CalibrateError::TooFewSamples { found, need, .. } => assert_eq!((found, need), (MIN_SCREEN_POINTS_PER_PLANE - 1, MIN_SCREEN_POINTS_PER_PLANE)),
        e => panic!("{e}"),
    }
}

#[test]
fn points_on_one_projector_row_are_degenerate() {
    let rig = Rig::flat();
    let points: Vec<_> = rig.points(0.0, 1).into_iter().filter(|p| p.projector_px[1] == 360.0).collect();
    assert!(points.len() >= MIN_SCREEN_POINTS_PER_PLANE);
    assert!(matches!(refusal(&rig.input(points)), CalibrateError::DegenerateGeometry { .. }));
}

#[test]
fn a_sheet_seen_edge_on_is_refused() {
    let rig = Rig::flat();
    let mut input = rig.input(rig.points(0.0, 1));
    // The sheet's plane through the camera centre.
    input.camera_from_sheets[0] = Isometry3::from_parts(Translation3::new(0.0, 0.0, 1.5), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2));
    assert!(matches!(refusal(&input), CalibrateError::DegenerateGeometry { .. }));
}

#[test]
fn nearly_parallel_walls_give_no_fold() {
    let rig = Rig::flat();
    let mut input = rig.input(rig.points(0.0, 1));
    // Two planes 1° apart crossing at the screen's centre: each gets half the points.
    let camera_from_world = rig.world_from_camera.inverse();
    let turn = |a: f64| camera_from_world * rig.panels[0] * Isometry3::rotation(Vector3::y() * a);
    input.camera_from_sheets = vec![turn(0.5f64.to_radians()), turn(-0.5f64.to_radians())];
    assert!(matches!(refusal(&input), CalibrateError::DegenerateGeometry { .. }), "{:?}", calibrate_planar_screen(&input).map(|f| f.planes));
}

#[test]
fn malformed_input_names_the_field() {
    let rig = Rig::flat();
    let base = rig.input(rig.points(0.0, 1));
    let mut nan = base.clone();
    nan.points[3].image_px[1] = f64::NAN;
    assert!(matches!(refusal(&nan), CalibrateError::InvalidInput { ref input, .. } if input == "points[3]"));
    let mut outside = base.clone();
    outside.points[0].projector_px = [1030.0, 10.0];
    assert!(matches!(refusal(&outside), CalibrateError::InvalidInput { ref input, .. } if input == "points[0].projector_px"));
    let mut three = base.clone();
    three.camera_from_sheets = vec![base.camera_from_sheets[0]; 3];
    assert!(matches!(refusal(&three), CalibrateError::InvalidInput { ref input, .. } if input == "camera_from_sheets"));
    let mut none = base.clone();
    none.camera_from_sheets.clear();
    assert!(matches!(refusal(&none), CalibrateError::InvalidInput { .. }));
    let mut zero = base;
    zero.projector_height_px = 0;
    assert!(matches!(refusal(&zero), CalibrateError::InvalidInput { .. }));
}
