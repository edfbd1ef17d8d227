//! Camera matrix and plumb-bob distortion from views of an AprilTag board, through
//! OpenCV's `calibrateCamera` (Zhang's homography initialisation, then Levenberg–
//! Marquardt over the intrinsics and every view's pose at once).
//!
//! The corners come from `vilcap_apriltag::tag_observations` (OpenCV's pixel convention,
//! as `CameraIntrinsics` has it); the board's geometry from `Board::tag_corners_m`. The
//! residuals, the poses' use and the covered area are recomputed here in double
//! precision with `CameraIntrinsics::project`, the model every later stage uses, so the
//! numbers reported describe the calibration as it will be used, not OpenCV's view of it.

use crate::coverage::CoveredArea;
use crate::cv::{isometry_from_rt, points2f, points3f, values};
use crate::error::CalibrateError;
use nalgebra::{Isometry3, Point3};
use opencv::calib3d;
use opencv::core::{Mat, Point2f, Point3f, Size, TermCriteria, Vector};
use vilcap_apriltag::{Board, TagObservation};
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

/// Fewer views cannot separate the focal length from the distance and the distortion
/// from the tilt (Zhang needs three for K alone; five coefficients need more).
pub const MIN_VIEWS: usize = 6;
/// Four tags: a view's pose (six unknowns) rests on more than one tag's corners, so one
/// misdetected tag cannot carry it.
pub const MIN_CORNERS_PER_VIEW: usize = 16;
const MAX_ITERATIONS: i32 = 200;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageSize {
    pub width_px: u32,
    pub height_px: u32,
}

/// Which coefficients the fit frees. Both fill `DistortionModel::PlumbBob`'s five
/// `[k1, k2, p1, p2, k3]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LensModel {
    /// All five free.
    PlumbBob,
    /// `k3 = 0`: for views that do not reach far enough off-axis to tell r⁶ from r⁴,
    /// where a free k3 trades against k2 and extrapolates wildly.
    PlumbBobFixedK3,
}

#[derive(Debug, Clone, PartialEq)]
pub struct IntrinsicsFit {
    /// `camera_from_world` is the identity: extrinsics are another calibration's.
    pub intrinsics: CameraIntrinsics,
    /// The fit's own standard deviations (OpenCV's, from the Jacobian and the residual):
    /// what the corners' noise leaves uncertain, not any bias.
    pub std_dev: IntrinsicsStdDev,
    /// RMS over every corner used of its distance to its reprojection, pixels.
    pub rms_px: f64,
    /// The same per view, in the order given.
    pub view_rms_px: Vec<f64>,
    /// Each view's board pose, `p_camera = camera_from_board · p_board`.
    pub camera_from_board: Vec<Isometry3<f64>>,
    /// Corners used per view (tags of other boards and tags seen twice are left out).
    pub view_corners: Vec<usize>,
    /// The convex hull of every corner used: where the model was constrained.
    pub covered: CoveredArea,
}

/// One standard deviation of each estimated parameter (a fixed one has 0).
#[derive(Debug, Clone, PartialEq)]
pub struct IntrinsicsStdDev {
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    /// `[k1, k2, p1, p2, k3]`.
    pub distortion: Vec<f64>,
}

impl IntrinsicsFit {
    pub fn corners_used(&self) -> usize {
        self.view_corners.iter().sum()
    }
}

/// One view's board points and their pixels.
type ViewPoints = (Vec<Point3<f64>>, Vec<[f64; 2]>);

/// One view's usable corners: board points and their pixels, ascending by tag id.
fn view_points(board: &Board, view: usize, tags: &[TagObservation], size: ImageSize) -> Result<ViewPoints, CalibrateError> {
    let mut ids: Vec<u32> = tags.iter().map(|t| t.id).filter(|id| board.tag_position(*id).is_some()).collect();
    ids.sort_unstable();
    let (mut object, mut image) = (Vec::new(), Vec::new());
    for (k, id) in ids.iter().enumerate() {
        // A tag seen twice is ambiguous: neither copy is used.
        if (k > 0 && ids[k - 1] == *id) || ids.get(k + 1) == Some(id) {
            continue;
        }
        let tag = tags.iter().find(|t| t.id == *id).expect("the id came from the tags");
        for c in tag.corners_px {
            if !(c[0].is_finite() && c[1].is_finite()) {
                return Err(CalibrateError::invalid(format!("views[{view}] tag {id}"), format!("corner {c:?} px is not finite")));
            }
            let (w, h) = (f64::from(size.width_px), f64::from(size.height_px));
            if !(-0.5..w - 0.5).contains(&c[0]) || !(-0.5..h - 0.5).contains(&c[1]) {
                return Err(CalibrateError::invalid(format!("views[{view}] tag {id}"), format!("corner {c:?} px lies outside the {w} × {h} px image")));
            }
        }
        object.extend(board.tag_corners_m(*id).map_err(|e| CalibrateError::invalid("board", e.to_string()))?);
        image.extend(tag.corners_px);
    }
    if object.len() < MIN_CORNERS_PER_VIEW {
        return Err(CalibrateError::TooFewCorners { view, found: object.len(), need: MIN_CORNERS_PER_VIEW });
    }
    Ok((object, image))
}

/// Intrinsics and distortion from `views` of `board` (each view: the tags detected in one
/// image of `image_size`), with every view's pose and residual. Refuses fewer than
/// [`MIN_VIEWS`] views or a view with fewer than [`MIN_CORNERS_PER_VIEW`] usable corners.
pub fn calibrate_intrinsics(board: &Board, views: &[Vec<TagObservation>], image_size: ImageSize, model: LensModel) -> Result<IntrinsicsFit, CalibrateError> {
    board.validate().map_err(|e| CalibrateError::invalid("board", e.to_string()))?;
    if image_size.width_px < 2 || image_size.height_px < 2 || image_size.width_px > i32::MAX as u32 || image_size.height_px > i32::MAX as u32 {
        return Err(CalibrateError::invalid("image_size", format!("{} × {} px", image_size.width_px, image_size.height_px)));
    }
    if views.len() < MIN_VIEWS {
        return Err(CalibrateError::TooFewViews { found: views.len(), need: MIN_VIEWS });
    }
    let points = views.iter().enumerate().map(|(v, tags)| view_points(board, v, tags, image_size)).collect::<Result<Vec<_>, _>>()?;

    let object: Vector<Vector<Point3f>> = points.iter().map(|(o, _)| points3f(o)).collect();
    let image: Vector<Vector<Point2f>> = points.iter().map(|(_, i)| points2f(i)).collect();
    let (mut camera_matrix, mut distortion) = (Mat::default(), Mat::default());
    let (mut rvecs, mut tvecs) = (Vector::<Mat>::new(), Vector::<Mat>::new());
    let (mut std_intrinsics, mut std_extrinsics, mut per_view) = (Mat::default(), Mat::default(), Mat::default());
    let flags = match model {
        LensModel::PlumbBob => 0,
        LensModel::PlumbBobFixedK3 => calib3d::CALIB_FIX_K3,
    };
    let criteria = TermCriteria::new(opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS, MAX_ITERATIONS, f64::EPSILON)
        .map_err(CalibrateError::opencv("TermCriteria"))?;
    let size = Size::new(image_size.width_px as i32, image_size.height_px as i32);
    calib3d::calibrate_camera_extended(
        &object,
        &image,
        size,
        &mut camera_matrix,
        &mut distortion,
        &mut rvecs,
        &mut tvecs,
        &mut std_intrinsics,
        &mut std_extrinsics,
        &mut per_view,
        flags,
        criteria,
    )
    .map_err(CalibrateError::opencv("calibrateCamera"))?;
    let sd = values(&std_intrinsics, "stdDeviationsIntrinsics")?;
    if sd.len() < 9 {
        return Err(CalibrateError::OpenCv { operation: "calibrateCamera", message: format!("{} standard deviations of the intrinsics", sd.len()) });
    }
    let std_dev = IntrinsicsStdDev { fx_px: sd[0], fy_px: sd[1], cx_px: sd[2], cy_px: sd[3], distortion: sd[4..9].to_vec() };

    let k = values(&camera_matrix, "cameraMatrix")?;
    let d = values(&distortion, "distCoeffs")?;
    if k.len() != 9 || d.len() < 5 {
        return Err(CalibrateError::OpenCv { operation: "calibrateCamera", message: format!("{} camera-matrix values and {} coefficients", k.len(), d.len()) });
    }
    let intrinsics = CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: image_size.width_px,
        image_height_px: image_size.height_px,
        fx_px: k[0],
        fy_px: k[4],
        cx_px: k[2],
        cy_px: k[5],
        distortion_model: DistortionModel::PlumbBob,
        distortion_coefficients: d[..5].to_vec(),
        camera_from_world: Pose::IDENTITY,
    };
    intrinsics.validate().map_err(|f| CalibrateError::Unphysical { quantity: "intrinsics", reason: f.to_string() })?;

    let mut camera_from_board = Vec::with_capacity(views.len());
    let (mut view_rms_px, mut view_corners, mut all_px, mut sum2) = (Vec::new(), Vec::new(), Vec::new(), 0.0);
    for (v, (object, image)) in points.iter().enumerate() {
        let pose = isometry_from_rt(&rvecs.get(v).map_err(CalibrateError::opencv("rvecs"))?, &tvecs.get(v).map_err(CalibrateError::opencv("tvecs"))?)?;
        let mut view2 = 0.0;
        for (p, q) in object.iter().zip(image) {
            let r = intrinsics
                .project(&(pose * p))
                .ok_or_else(|| CalibrateError::Unphysical { quantity: "view pose", reason: format!("views[{v}]: the board lies behind the camera") })?;
            view2 += (r.x - q[0]).powi(2) + (r.y - q[1]).powi(2);
        }
        sum2 += view2;
        view_rms_px.push((view2 / object.len() as f64).sqrt());
        view_corners.push(object.len());
        all_px.extend_from_slice(image);
        camera_from_board.push(pose);
    }
    let rms_px = (sum2 / all_px.len() as f64).sqrt();
    let covered = CoveredArea::from_points(&all_px, image_size.width_px, image_size.height_px);
    Ok(IntrinsicsFit { intrinsics, std_dev, rms_px, view_rms_px, camera_from_board, view_corners, covered })
}
