//! Planar screen calibration from one camera position (the seed's §5.2.1, made exact):
//! the 3-D point `s(p)` in `W` of every projector pixel, as one homography per screen
//! plane (`ScreenGeometry`), with the fold of a corner screen.
//!
//! **What is measured.** A camera of known intrinsics, fixed while it looks, sees
//! 1. the tracking board at a known pose in `W` (`world_from_board`, from the
//!    kinematics or the tracker's rig frame) — its solved pose `camera_from_board`
//!    places the camera in `W`;
//! 2. per screen plane, a printed tag sheet held flat on that plane — its solved pose
//!    `camera_from_sheet` gives the plane (the sheet's z axis is the plane's normal);
//! 3. fiducials the projector draws at known projector pixels (`ProjectedPoint`).
//!
//! Each fiducial's camera ray meets the screen plane(s); on a corner screen the nearest
//! hit in front of the camera is the wall it is on (a concave corner seen from inside:
//! the other wall's plane, beyond the fold, lies behind). Points whose group (the four
//! corners of one projected tag) does not land wholly on one plane are dropped: a tag
//! bent across the fold has biased corners. Per plane, `plane_m_from_projector_px` is
//! fitted to the plane points (a pinhole projector onto a plane is exactly a
//! homography); points off by more than `OUTLIER_FACTOR` × the median residual are
//! dropped and the fit redone. The fold is the two planes' 3-D intersection line mapped
//! into projector pixels through both homographies.
//!
//! **Where the seed is loose.** §5.2.1 poses the camera in the screen's coordinates from
//! the projected fiducials with their "known projected size", i.e. it needs the metric
//! size of the projected pattern on the screen (a ruler), and its homography "only works
//! for planar parallelograms". Here nothing on the screen is measured by hand: the
//! plane comes from a printed sheet of known print size, the metric positions from the
//! camera rays, and any projector keystone is in the homography. A sheet's thickness
//! (paper, ≈ 0.1 mm) offsets the plane by that much along its normal; it is below the
//! figures' resolution and not corrected.

mod homography;

use crate::error::CalibrateError;
use homography::{fit_homography, map_point};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use vilcap_scene::calibration::{CameraIntrinsics, Fold, Pose, ScreenGeometry, ScreenPlane, SCREEN_FORMAT_VERSION};

/// Fewest points a plane's homography is fitted from (four determine it; more average
/// the noise and let an outlier be seen).
pub const MIN_SCREEN_POINTS_PER_PLANE: usize = 8;
/// A point whose residual exceeds this many times the plane's median is an outlier.
pub const OUTLIER_FACTOR: f64 = 6.0;
/// Residuals below this (metres) are never outliers: the median of exact data is ~0.
pub const OUTLIER_FLOOR_M: f64 = 1e-5;
/// Corner-screen planes closer than this to parallel give no usable fold.
pub const MIN_FOLD_ANGLE_RAD: f64 = 0.05;

/// One fiducial point: where the camera saw it, which projector pixel drew it (pixel
/// centres at integers, as `ScreenGeometry`), and its group (the tag it is a corner of).
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectedPoint {
    pub group: u32,
    /// OpenCV's pixel convention, distorted (as detected).
    pub image_px: [f64; 2],
    pub projector_px: [f64; 2],
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlanarScreenInput {
    /// The camera's intrinsics and distortion (its `camera_from_world` is not used).
    pub intrinsics: CameraIntrinsics,
    /// The tracking board's pose in `W` when the camera saw it.
    pub world_from_board: Isometry3<f64>,
    /// The same board as the camera solved it.
    pub camera_from_board: Isometry3<f64>,
    /// Per screen plane, a sheet lying on it (z its normal, either sign): one for a flat
    /// screen, two for a corner screen, in the order the result's planes take.
    pub camera_from_sheets: Vec<Isometry3<f64>>,
    pub points: Vec<ProjectedPoint>,
    pub projector_width_px: u32,
    pub projector_height_px: u32,
}

/// How well one plane's homography fits its points, in metres on the plane.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneResidual {
    pub points_used: usize,
    pub outliers_dropped: usize,
    pub rms_m: f64,
    pub max_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlanarScreenFit {
    pub geometry: ScreenGeometry,
    pub planes: Vec<PlaneResidual>,
    /// Groups left out because a point missed every plane or the group spanned two.
    pub groups_dropped: usize,
    /// Points on the other side of the fitted fold than the plane their ray met
    /// (0 on a flat screen).
    pub fold_misassigned: usize,
    pub world_from_camera: Isometry3<f64>,
}

/// A screen plane in the camera frame: `normal · p = offset`, the normal toward the
/// camera (so `offset < 0`), and the plane's frame.
struct CameraPlane {
    normal: Vector3<f64>,
    offset: f64,
    camera_from_plane: Isometry3<f64>,
}

fn finite_pose(pose: &Isometry3<f64>, what: &str) -> Result<(), CalibrateError> {
    let ok = pose.translation.vector.iter().chain(pose.rotation.coords.iter()).all(|v| v.is_finite());
    if ok {
        Ok(())
    } else {
        Err(CalibrateError::invalid(what, "pose has a non-finite value"))
    }
}

impl CameraPlane {
    fn from_sheet(camera_from_sheet: &Isometry3<f64>, k: usize) -> Result<CameraPlane, CalibrateError> {
        let mut normal = camera_from_sheet.rotation * Vector3::z();
        let origin = camera_from_sheet.translation.vector;
        let mut offset = normal.dot(&origin);
        // The camera must be well off the plane: a sheet seen edge-on gives no plane.
        if offset.is_nan() || offset.abs() <= 1e-3 * origin.norm().max(1e-9) {
            return Err(CalibrateError::DegenerateGeometry { reason: format!("sheet {k}: the camera lies in the sheet's plane (seen edge-on)") });
        }
        let mut rotation = camera_from_sheet.rotation;
        if offset > 0.0 {
            // Turn the frame half a turn about its x axis so that z faces the camera.
            normal = -normal;
            offset = -offset;
            rotation *= UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        }
        Ok(CameraPlane { normal, offset, camera_from_plane: Isometry3::from_parts(Translation3::from(origin), rotation) })
    }

    /// Distance along the ray `d` (camera frame) to the plane, if in front.
    fn hit(&self, d: &Vector3<f64>) -> Option<f64> {
        let along = self.normal.dot(d);
        let s = self.offset / along;
        (along < 0.0 && s.is_finite() && s > 0.0).then_some(s)
    }
}

fn validate(input: &PlanarScreenInput) -> Result<(), CalibrateError> {
    input.intrinsics.validate().map_err(|f| CalibrateError::invalid("intrinsics", f.to_string()))?;
    finite_pose(&input.world_from_board, "world_from_board")?;
    finite_pose(&input.camera_from_board, "camera_from_board")?;
    if !(1..=2).contains(&input.camera_from_sheets.len()) {
        return Err(CalibrateError::invalid("camera_from_sheets", format!("{} sheets: a screen has one plane or two (a corner)", input.camera_from_sheets.len())));
    }
    for (k, s) in input.camera_from_sheets.iter().enumerate() {
        finite_pose(s, &format!("camera_from_sheets[{k}]"))?;
    }
    if input.projector_width_px == 0 || input.projector_height_px == 0 {
        return Err(CalibrateError::invalid("projector_width_px", "projector resolution must be positive"));
    }
    let (w, h) = (f64::from(input.projector_width_px), f64::from(input.projector_height_px));
    for (i, p) in input.points.iter().enumerate() {
        if !p.image_px.iter().chain(&p.projector_px).all(|v| v.is_finite()) {
            return Err(CalibrateError::invalid(format!("points[{i}]"), "a coordinate is not finite"));
        }
        let [x, y] = p.projector_px;
        if !(x >= -0.5 && x <= w - 0.5 && y >= -0.5 && y <= h - 0.5) {
            return Err(CalibrateError::invalid(format!("points[{i}].projector_px"), format!("({x}, {y}) is outside the {w} × {h} projector")));
        }
    }
    Ok(())
}

/// The screen's planes and homographies from the measurements; see the module doc.
pub fn calibrate_planar_screen(input: &PlanarScreenInput) -> Result<PlanarScreenFit, CalibrateError> {
    validate(input)?;
    let planes = input.camera_from_sheets.iter().enumerate().map(|(k, s)| CameraPlane::from_sheet(s, k)).collect::<Result<Vec<_>, _>>()?;
    // Each point: its ray, the nearest plane it meets in front, the camera-frame point.
    let mut hits: Vec<Option<(usize, Point3<f64>)>> = Vec::with_capacity(input.points.len());
    for p in &input.points {
        let hit = match input.intrinsics.undistort(p.image_px, None) {
            Ok(n) => {
                let d = Vector3::new(n[0], n[1], 1.0);
                planes.iter().enumerate().filter_map(|(k, pl)| pl.hit(&d).map(|s| (k, s))).min_by(|a, b| a.1.total_cmp(&b.1)).map(|(k, s)| (k, Point3::from(d * s)))
            }
            Err(_) => None,
        };
        hits.push(hit);
    }
    // A group counts only if all its points met the same plane.
    let mut group_plane: std::collections::BTreeMap<u32, Option<usize>> = std::collections::BTreeMap::new();
    for (p, h) in input.points.iter().zip(&hits) {
        let entry = group_plane.entry(p.group).or_insert_with(|| h.map(|x| x.0));
        if *entry != h.map(|x| x.0) {
            *entry = None;
        }
    }
    let groups_dropped = group_plane.values().filter(|v| v.is_none()).count();

    let mut out_planes = Vec::new();
    let mut residuals = Vec::new();
    let mut camera_from_planes = Vec::new();
    let mut fits: Vec<(Matrix3<f64>, Vec<Vector2<f64>>)> = Vec::new();
    for (k, plane) in planes.iter().enumerate() {
        let (px, pc): (Vec<Vector2<f64>>, Vec<Point3<f64>>) = input
            .points
            .iter()
            .zip(&hits)
            .filter_map(|(p, h)| match h {
                Some((j, x)) if *j == k && group_plane.get(&p.group) == Some(&Some(k)) => Some((Vector2::from(p.projector_px), *x)),
                _ => None,
            })
            .unzip();
        let what = format!("screen plane {k}");
        if px.len() < MIN_SCREEN_POINTS_PER_PLANE {
            return Err(CalibrateError::TooFewSamples { input: format!("{what}: fiducial points on the plane"), found: px.len(), need: MIN_SCREEN_POINTS_PER_PLANE });
        }
        // The plane's frame: origin at the points' centroid, z toward the camera (the
        // object's side), x the sheet's x axis.
        let centroid = pc.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / pc.len() as f64;
        let on_plane = centroid - plane.normal * (plane.normal.dot(&centroid) - plane.offset);
        let camera_from_plane = Isometry3::from_parts(Translation3::from(on_plane), plane.camera_from_plane.rotation);
        let plane_from_camera = camera_from_plane.inverse();
        let xy: Vec<Vector2<f64>> = pc.iter().map(|p| (plane_from_camera * p).xy().coords).collect();
        let (h, used, dropped) = robust_fit(&px, &xy, &what)?;
        let r: Vec<f64> = used.iter().map(|&i| map_point(&h, &px[i]).map_or(f64::INFINITY, |m| (m - xy[i]).norm())).collect();
        residuals.push(PlaneResidual {
            points_used: used.len(),
            outliers_dropped: dropped,
            rms_m: (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt(),
            max_m: r.iter().copied().fold(0.0, f64::max),
        });
        camera_from_planes.push(camera_from_plane);
        fits.push((h, used.iter().map(|&i| px[i]).collect()));
    }

    let world_from_camera = input.world_from_board * input.camera_from_board.inverse();
    let (fold, fold_misassigned) = if planes.len() == 2 { fold_line(&planes, &camera_from_planes, &fits)? } else { (None, 0) };
    for ((h, _), cfp) in fits.iter().zip(&camera_from_planes) {
        out_planes.push(ScreenPlane { world_from_plane: Pose::from_isometry(&(world_from_camera * cfp)), plane_m_from_projector_px: Some(to_rows(h)) });
    }
    let geometry = ScreenGeometry {
        format_version: SCREEN_FORMAT_VERSION,
        projector_width_px: input.projector_width_px,
        projector_height_px: input.projector_height_px,
        planes: out_planes,
        fold,
        dense_map: None,
    };
    geometry.validate().map_err(|f| CalibrateError::Unphysical { quantity: "screen geometry", reason: f.to_string() })?;
    Ok(PlanarScreenFit { geometry, planes: residuals, groups_dropped, fold_misassigned, world_from_camera })
}

fn to_rows(h: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| h[(i, j)]))
}

/// Fit, drop points beyond `OUTLIER_FACTOR` × the median residual, refit (twice at most).
/// Returns the homography, the indices used and how many were dropped.
fn robust_fit(px: &[Vector2<f64>], xy: &[Vector2<f64>], what: &str) -> Result<(Matrix3<f64>, Vec<usize>, usize), CalibrateError> {
    let mut used: Vec<usize> = (0..px.len()).collect();
    let mut h = fit_homography(px, xy, what)?;
    for _ in 0..2 {
        let r: Vec<f64> = used.iter().map(|&i| map_point(&h, &px[i]).map_or(f64::INFINITY, |m| (m - xy[i]).norm())).collect();
        let mut sorted = r.clone();
        sorted.sort_by(f64::total_cmp);
        let limit = (OUTLIER_FACTOR * sorted[sorted.len() / 2]).max(OUTLIER_FLOOR_M);
        let keep: Vec<usize> = used.iter().zip(&r).filter(|(_, r)| **r <= limit).map(|(i, _)| *i).collect();
        if keep.len() == used.len() {
            break;
        }
        if keep.len() < MIN_SCREEN_POINTS_PER_PLANE {
            return Err(CalibrateError::TooFewSamples { input: format!("{what}: fiducial points that fit the plane's homography"), found: keep.len(), need: MIN_SCREEN_POINTS_PER_PLANE });
        }
        used = keep;
        let (s, d): (Vec<_>, Vec<_>) = used.iter().map(|&i| (px[i], xy[i])).unzip();
        h = fit_homography(&s, &d, what)?;
    }
    Ok((h, used.clone(), px.len() - used.len()))
}

/// The fold: the planes' intersection line, through each plane's inverse homography into
/// projector pixels (four points, two per plane, fitted by one line), oriented so that
/// plane 0's points are on its non-positive side. Also counts the points on the wrong side.
fn fold_line(planes: &[CameraPlane], camera_from_planes: &[Isometry3<f64>], fits: &[(Matrix3<f64>, Vec<Vector2<f64>>)]) -> Result<(Option<Fold>, usize), CalibrateError> {
    let (n0, n1) = (planes[0].normal, planes[1].normal);
    let u = n0.cross(&n1);
    if u.norm().is_nan() || u.norm() <= MIN_FOLD_ANGLE_RAD.sin() {
        return Err(CalibrateError::DegenerateGeometry { reason: format!("the two screen planes are {:.2}° from parallel: no fold", u.norm().asin().to_degrees()) });
    }
    let u = u.normalize();
    // The line's point nearest the midpoint of the two planes' origins.
    let m = 0.5 * (camera_from_planes[0].translation.vector + camera_from_planes[1].translation.vector);
    let a = Matrix3::from_rows(&[n0.transpose(), n1.transpose(), u.transpose()]);
    let q = a.try_inverse().ok_or_else(|| CalibrateError::DegenerateGeometry { reason: "the fold line cannot be solved".into() })? * Vector3::new(planes[0].offset, planes[1].offset, u.dot(&m));
    let reach = (camera_from_planes[0].translation.vector - camera_from_planes[1].translation.vector).norm().max(0.1);
    let mut pts = Vec::new();
    for (k, (h, _)) in fits.iter().enumerate() {
        let inv = h.try_inverse().ok_or_else(|| CalibrateError::DegenerateGeometry { reason: format!("screen plane {k}: singular homography") })?;
        for s in [-reach, reach] {
            let xy = (camera_from_planes[k].inverse() * Point3::from(q + u * s)).xy().coords;
            let p = map_point(&inv, &xy).ok_or_else(|| CalibrateError::DegenerateGeometry { reason: format!("screen plane {k}: the fold maps to infinity in the projector") })?;
            pts.push(p);
        }
    }
    // Total least squares line through the four points.
    let c = pts.iter().fold(Vector2::zeros(), |a, p| a + p) / pts.len() as f64;
    let cov = pts.iter().fold(nalgebra::Matrix2::zeros(), |a, p| a + (p - c) * (p - c).transpose());
    let eig = cov.symmetric_eigen();
    let imin = if eig.eigenvalues[0] <= eig.eigenvalues[1] { 0 } else { 1 };
    let n = eig.eigenvectors.column(imin).into_owned();
    let mut line = [n.x, n.y, -n.dot(&c)];
    let side = |l: &[f64; 3], p: &Vector2<f64>| l[0] * p.x + l[1] * p.y + l[2];
    let mean0 = fits[0].1.iter().fold(Vector2::zeros(), |a, p| a + p) / fits[0].1.len() as f64;
    if side(&line, &mean0) > 0.0 {
        line = line.map(|v| -v);
    }
    let wrong = fits[0].1.iter().filter(|p| side(&line, p) > 0.0).count() + fits[1].1.iter().filter(|p| side(&line, p) <= 0.0).count();
    if 2 * wrong > fits[0].1.len().min(fits[1].1.len()) {
        return Err(CalibrateError::Unphysical { quantity: "fold", reason: format!("{wrong} fiducial points lie on the other side of the fold than the plane they met") });
    }
    Ok((Some(Fold { line_abc_projector_px: line }), wrong))
}
